<!-- A network drawn by hand (tests/support/chain_network.hpp: HandDrawnNetwork): a four-way junction A, a T-junction B 20 m east of it and a T-junction C 25 m south, one lane of 0.7 m per road. -->
<edges>
  <edge id="wA_A" from="wA" to="A" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="A_wA" from="A" to="wA" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="nA_A" from="nA" to="A" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="A_nA" from="A" to="nA" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="A_B" from="A" to="B" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="B_A" from="B" to="A" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="A_C" from="A" to="C" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="C_A" from="C" to="A" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="nB_B" from="nB" to="B" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="B_nB" from="B" to="nB" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="eB_B" from="eB" to="B" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="B_eB" from="B" to="eB" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="wC_C" from="wC" to="C" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="C_wC" from="C" to="wC" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="eC_C" from="eC" to="C" numLanes="1" speed="1.5" width="0.7"/>
  <edge id="C_eC" from="C" to="eC" numLanes="1" speed="1.5" width="0.7"/>
</edges>
