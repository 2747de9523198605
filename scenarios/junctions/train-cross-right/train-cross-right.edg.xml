<?xml version="1.0" encoding="UTF-8"?>
<edges>
  <edge id="NC" from="N_in" to="C" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
  <edge id="CN" from="C" to="N_out" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
  <edge id="EC" from="E_in" to="C" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
  <edge id="CE" from="C" to="E_out" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
  <edge id="SC" from="S_in" to="C" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
  <edge id="CS" from="C" to="S_out" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
  <edge id="WC" from="W_in" to="C" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
  <edge id="CW" from="C" to="W_out" numLanes="2" width="0.700" speed="1.500" spreadType="right"/>
</edges>
