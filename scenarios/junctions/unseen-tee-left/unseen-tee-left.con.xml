<?xml version="1.0" encoding="UTF-8"?>
<!-- One movement per incoming lane and one per exit lane; left turns along the straight chord. -->
<connections>
  <connection from="NC" to="CS" fromLane="0" toLane="0"/>
  <connection from="NC" to="CE" fromLane="1" toLane="0" shape="-0.350,1.400 1.400,-0.350"/>
  <connection from="EC" to="CS" fromLane="0" toLane="1" shape="1.400,0.350 -0.350,-1.400"/>
  <connection from="SC" to="CN" fromLane="0" toLane="0"/>
</connections>
