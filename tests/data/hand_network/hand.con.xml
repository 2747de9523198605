<!-- A network drawn by hand (tests/support/chain_network.hpp: HandDrawnNetwork): a four-way junction A, a T-junction B 20 m east of it and a T-junction C 25 m south, one lane of 0.7 m per road. -->
<connections>
  <connection from="wA_A" to="A_B" fromLane="0" toLane="0"/>
  <connection from="B_A" to="A_wA" fromLane="0" toLane="0"/>
  <connection from="nA_A" to="A_C" fromLane="0" toLane="0"/>
  <connection from="C_A" to="A_nA" fromLane="0" toLane="0"/>
  <connection from="A_B" to="B_eB" fromLane="0" toLane="0"/>
  <connection from="eB_B" to="B_nB" fromLane="0" toLane="0"/>
  <connection from="nB_B" to="B_A" fromLane="0" toLane="0"/>
  <connection from="wC_C" to="C_eC" fromLane="0" toLane="0"/>
  <connection from="eC_C" to="C_A" fromLane="0" toLane="0"/>
  <connection from="A_C" to="C_wC" fromLane="0" toLane="0"/>
</connections>
