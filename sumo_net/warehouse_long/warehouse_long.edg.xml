<?xml version="1.0" encoding="UTF-8"?>
<!-- <road>_in approaches the centre, <road>_out leaves it. With the default
     spreadType="right" each direction's lanes lie to the right of the node
     axis: lane 0 is the outer (rightmost) lane, lane 1 the inner one. -->
<edges>
  <edge id="n_in"  from="n" to="c" numLanes="2" width="0.7" speed="1.5"/>
  <edge id="n_out" from="c" to="n" numLanes="2" width="0.7" speed="1.5"/>
  <edge id="e_in"  from="e" to="c" numLanes="2" width="0.7" speed="1.5"/>
  <edge id="e_out" from="c" to="e" numLanes="2" width="0.7" speed="1.5"/>
  <edge id="s_in"  from="s" to="c" numLanes="2" width="0.7" speed="1.5"/>
  <edge id="s_out" from="c" to="s" numLanes="2" width="0.7" speed="1.5"/>
  <edge id="w_in"  from="w" to="c" numLanes="2" width="0.7" speed="1.5"/>
  <edge id="w_out" from="c" to="w" numLanes="2" width="0.7" speed="1.5"/>
</edges>
