<?xml version="1.0" encoding="UTF-8"?>
<!-- One movement per incoming lane and one per exit lane; left turns along the straight chord. -->
<connections>
  <connection from="NC" to="CW" fromLane="0" toLane="0"/>
  <connection from="NC" to="CS" fromLane="1" toLane="1"/>
  <connection from="NC" to="CS" fromLane="2" toLane="2"/>
  <connection from="EC" to="CN" fromLane="0" toLane="0"/>
  <connection from="EC" to="CW" fromLane="1" toLane="1"/>
  <connection from="EC" to="CW" fromLane="2" toLane="2"/>
  <connection from="SC" to="CE" fromLane="0" toLane="0"/>
  <connection from="SC" to="CN" fromLane="1" toLane="1"/>
  <connection from="SC" to="CN" fromLane="2" toLane="2"/>
  <connection from="WC" to="CS" fromLane="0" toLane="0"/>
  <connection from="WC" to="CE" fromLane="1" toLane="1"/>
  <connection from="WC" to="CE" fromLane="2" toLane="2"/>
</connections>
