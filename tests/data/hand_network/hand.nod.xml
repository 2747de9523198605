<!-- A network drawn by hand (tests/support/chain_network.hpp: HandDrawnNetwork): a four-way junction A, a T-junction B 20 m east of it and a T-junction C 25 m south, one lane of 0.7 m per road. -->
<nodes>
  <node id="A" x="0" y="0" type="priority"/>
  <node id="B" x="20" y="0" type="priority"/>
  <node id="C" x="0" y="-25" type="priority"/>
  <node id="wA" x="-8" y="0" type="dead_end"/>
  <node id="nA" x="0" y="8" type="dead_end"/>
  <node id="nB" x="20" y="8" type="dead_end"/>
  <node id="eB" x="30" y="0" type="dead_end"/>
  <node id="wC" x="-9" y="-25" type="dead_end"/>
  <node id="eC" x="9" y="-25" type="dead_end"/>
</nodes>
