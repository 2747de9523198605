<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's warehouse intersection (docs/design.md §2.4): one central junction, four
     roads N, E, S, W. Right-hand traffic, 2 incoming + 2 outgoing lanes of
     0.7 m per road, so the junction is the 2.8 m x 2.8 m square around (0, 0);
     its explicit shape makes netconvert cut every edge exactly at +-1.4 m.
     The outer nodes sit 1.4 + 7.0 m out: approach and exit lanes are 7.00 m.

     Type right_before_left: a regulated type, so SUMO builds foe links and
     registers junction collisions (it does not for "unregulated"); unlike
     "priority" it treats all four approaches alike and builds no internal
     junction (waiting point) that would split the left turns into two
     internal lanes. The controller, not SUMO's right of way, orders robots. -->
<nodes>
  <node id="c" x="0.0" y="0.0" type="right_before_left"
        shape="-1.4,-1.4 1.4,-1.4 1.4,1.4 -1.4,1.4"/>
  <node id="n" x="0.0" y="8.4" type="dead_end"/>
  <node id="e" x="8.4" y="0.0" type="dead_end"/>
  <node id="s" x="0.0" y="-8.4" type="dead_end"/>
  <node id="w" x="-8.4" y="0.0" type="dead_end"/>
</nodes>
