<?xml version="1.0" encoding="UTF-8"?>
<!-- One movement per incoming lane: lane 0 goes straight to the opposite
     road's lane 0 (2.80 m), lane 1 turns left across the oncoming traffic to
     the left road's lane 1. The turns are straight chords (1.75 m x 1.75 m,
     2.475 m) as in the reference code: SUMO's default arcs would bring the
     two opposite turns within a robot width of each other (docs/design.md §2.4).
     Listing connections for an edge stops netconvert guessing others. -->
<connections>
  <connection from="n_in" to="s_out" fromLane="0" toLane="0"/>
  <connection from="n_in" to="e_out" fromLane="1" toLane="1" shape="-0.35,1.4 1.4,-0.35"/>
  <connection from="e_in" to="w_out" fromLane="0" toLane="0"/>
  <connection from="e_in" to="s_out" fromLane="1" toLane="1" shape="1.4,0.35 -0.35,-1.4"/>
  <connection from="s_in" to="n_out" fromLane="0" toLane="0"/>
  <connection from="s_in" to="w_out" fromLane="1" toLane="1" shape="0.35,-1.4 -1.4,0.35"/>
  <connection from="w_in" to="e_out" fromLane="0" toLane="0"/>
  <connection from="w_in" to="n_out" fromLane="1" toLane="1" shape="-1.4,-0.35 0.35,1.4"/>
</connections>
