<?xml version="1.0" encoding="UTF-8"?>
<!-- The long-approach variant of the warehouse intersection: the same junction
     and lanes (see ../warehouse/warehouse.nod.xml), with approach and exit
     lanes of 40 m instead of 7 m, so that up to a few hundred robots queue in
     the provisional phase at once (the |V_p| scaling benchmark, README).

     The paper's warehouse intersection (docs/design.md §2.4): one central junction, four
     roads N, E, S, W. Right-hand traffic, 2 incoming + 2 outgoing lanes of
     0.7 m per road, so the junction is the 2.8 m x 2.8 m square around (0, 0);
     its explicit shape makes netconvert cut every edge exactly at +-1.4 m.
     The outer nodes sit 1.4 + 40.0 m out: approach and exit lanes are 40.00 m.

     Type right_before_left: a regulated type, so SUMO builds foe links and
     registers junction collisions (it does not for "unregulated"); unlike
     "priority" it treats all four approaches alike and builds no internal
     junction (waiting point) that would split the left turns into two
     internal lanes. The controller, not SUMO's right of way, orders robots. -->
<nodes>
  <node id="c" x="0.0" y="0.0" type="right_before_left"
        shape="-1.4,-1.4 1.4,-1.4 1.4,1.4 -1.4,1.4"/>
  <node id="n" x="0.0" y="41.4" type="dead_end"/>
  <node id="e" x="41.4" y="0.0" type="dead_end"/>
  <node id="s" x="0.0" y="-41.4" type="dead_end"/>
  <node id="w" x="-41.4" y="0.0" type="dead_end"/>
</nodes>
