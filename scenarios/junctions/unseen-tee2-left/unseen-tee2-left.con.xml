<?xml version="1.0" encoding="UTF-8"?>
<!-- One movement per incoming lane and one per exit lane; left turns along the straight chord. -->
<connections>
  <connection from="NC" to="CS" fromLane="0" toLane="0"/>
  <connection from="NC" to="CS" fromLane="1" toLane="1"/>
  <connection from="NC" to="CE" fromLane="2" toLane="0" shape="-0.350,2.100 2.100,-0.350"/>
  <connection from="EC" to="CS" fromLane="0" toLane="2" shape="2.100,0.350 -0.350,-2.100"/>
  <connection from="SC" to="CN" fromLane="0" toLane="0"/>
  <connection from="SC" to="CN" fromLane="1" toLane="1"/>
</connections>
