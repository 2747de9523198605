<?xml version="1.0" encoding="UTF-8"?>
<!-- A junction variant (docs/design.md §18.7): 4 roads, 2 straight lane(s) per road, left turns no, right turns yes, lanes 0.750 m wide, approaches 6.000 m, exits 8.000 m, 1.500 m/s. -->
<nodes>
  <node id="C" x="0.000" y="0.000" type="right_before_left" shape="-2.250,-2.250 2.250,-2.250 2.250,2.250 -2.250,2.250"/>
  <node id="N_in" x="0.000" y="8.250" type="dead_end"/>
  <node id="N_out" x="0.000" y="10.250" type="dead_end"/>
  <node id="E_in" x="8.250" y="0.000" type="dead_end"/>
  <node id="E_out" x="10.250" y="0.000" type="dead_end"/>
  <node id="S_in" x="0.000" y="-8.250" type="dead_end"/>
  <node id="S_out" x="0.000" y="-10.250" type="dead_end"/>
  <node id="W_in" x="-8.250" y="0.000" type="dead_end"/>
  <node id="W_out" x="-10.250" y="0.000" type="dead_end"/>
</nodes>
