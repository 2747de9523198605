<?xml version="1.0" encoding="UTF-8"?>
<!-- A junction variant (docs/design.md §18.7): 3 roads, 2 straight lane(s) per road, left turns yes, right turns no, lanes 0.700 m wide, approaches 10.000 m, exits 7.000 m, 1.500 m/s. -->
<nodes>
  <node id="C" x="0.000" y="0.000" type="right_before_left" shape="-2.100,-2.100 2.100,-2.100 2.100,2.100 -2.100,2.100"/>
  <node id="N_in" x="0.000" y="12.100" type="dead_end"/>
  <node id="N_out" x="0.000" y="9.100" type="dead_end"/>
  <node id="E_in" x="12.100" y="0.000" type="dead_end"/>
  <node id="E_out" x="9.100" y="0.000" type="dead_end"/>
  <node id="S_in" x="0.000" y="-12.100" type="dead_end"/>
  <node id="S_out" x="0.000" y="-9.100" type="dead_end"/>
</nodes>
