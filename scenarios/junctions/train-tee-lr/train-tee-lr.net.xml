<?xml version="1.0" encoding="UTF-8"?>

<!-- built by netconvert from train-tee-lr.netccfg -->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.500" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.000,0.000" convBoundary="0.000,-8.400,8.400,8.400" origBoundary="-1.400,-8.400,8.400,8.400" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="1.500" length="2.800" width="0.700" shape="-1.050,1.400 -1.050,-1.400"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="1.500" length="2.475" width="0.700" shape="-0.350,1.400 1.400,-0.350"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="1.500" length="0.564" width="0.700" shape="1.400,1.050 1.247,1.072 1.137,1.137 1.072,1.247 1.050,1.400"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="1.500" length="2.475" width="0.700" shape="1.400,0.350 -0.350,-1.400"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="1.500" length="0.564" width="0.700" shape="1.050,-1.400 1.072,-1.247 1.137,-1.137 1.247,-1.072 1.400,-1.050"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="1.500" length="2.800" width="0.700" shape="0.350,-1.400 0.350,1.400"/>
    </edge>

    <edge id="CE" from="C" to="E_out" priority="-1">
        <lane id="CE_0" index="0" speed="1.500" length="7.000" width="0.700" shape="1.400,-1.050 8.400,-1.050"/>
        <lane id="CE_1" index="1" speed="1.500" length="7.000" width="0.700" shape="1.400,-0.350 8.400,-0.350"/>
    </edge>
    <edge id="CN" from="C" to="N_out" priority="-1">
        <lane id="CN_0" index="0" speed="1.500" length="7.000" width="0.700" shape="1.050,1.400 1.050,8.400"/>
        <lane id="CN_1" index="1" speed="1.500" length="7.000" width="0.700" shape="0.350,1.400 0.350,8.400"/>
    </edge>
    <edge id="CS" from="C" to="S_out" priority="-1">
        <lane id="CS_0" index="0" speed="1.500" length="7.000" width="0.700" shape="-1.050,-1.400 -1.050,-8.400"/>
        <lane id="CS_1" index="1" speed="1.500" length="7.000" width="0.700" shape="-0.350,-1.400 -0.350,-8.400"/>
    </edge>
    <edge id="EC" from="E_in" to="C" priority="-1">
        <lane id="EC_0" index="0" speed="1.500" length="7.000" width="0.700" shape="8.400,1.050 1.400,1.050"/>
        <lane id="EC_1" index="1" speed="1.500" length="7.000" width="0.700" shape="8.400,0.350 1.400,0.350"/>
    </edge>
    <edge id="NC" from="N_in" to="C" priority="-1">
        <lane id="NC_0" index="0" speed="1.500" length="7.000" width="0.700" shape="-1.050,8.400 -1.050,1.400"/>
        <lane id="NC_1" index="1" speed="1.500" length="7.000" width="0.700" shape="-0.350,8.400 -0.350,1.400"/>
    </edge>
    <edge id="SC" from="S_in" to="C" priority="-1">
        <lane id="SC_0" index="0" speed="1.500" length="7.000" width="0.700" shape="1.050,-8.400 1.050,-1.400"/>
        <lane id="SC_1" index="1" speed="1.500" length="7.000" width="0.700" shape="0.350,-8.400 0.350,-1.400"/>
    </edge>

    <junction id="C" type="right_before_left" x="0.000" y="0.000" incLanes="NC_0 NC_1 EC_0 EC_1 SC_0 SC_1" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_5_0" shape="-1.400,-1.400 1.400,-1.400 1.400,1.400 -1.400,1.400" customShape="1">
        <request index="0" response="000000" foes="000000" cont="0"/>
        <request index="1" response="100000" foes="101000" cont="0"/>
        <request index="2" response="000000" foes="000000" cont="0"/>
        <request index="3" response="000010" foes="100010" cont="0"/>
        <request index="4" response="000000" foes="000000" cont="0"/>
        <request index="5" response="001000" foes="001010" cont="0"/>
    </junction>
    <junction id="E_in" type="dead_end" x="8.400" y="0.000" incLanes="" intLanes="" shape="8.400,0.000 8.400,1.400"/>
    <junction id="E_out" type="dead_end" x="8.400" y="0.000" incLanes="CE_0 CE_1" intLanes="" shape="8.400,-1.400 8.400,0.000"/>
    <junction id="N_in" type="dead_end" x="0.000" y="8.400" incLanes="" intLanes="" shape="0.000,8.400 -1.400,8.400"/>
    <junction id="N_out" type="dead_end" x="0.000" y="8.400" incLanes="CN_0 CN_1" intLanes="" shape="1.400,8.400 0.000,8.400"/>
    <junction id="S_in" type="dead_end" x="0.000" y="-8.400" incLanes="" intLanes="" shape="0.000,-8.400 1.400,-8.400"/>
    <junction id="S_out" type="dead_end" x="0.000" y="-8.400" incLanes="CS_0 CS_1" intLanes="" shape="-1.400,-8.400 0.000,-8.400"/>

    <connection from="EC" to="CN" fromLane="0" toLane="0" via=":C_2_0" dir="r" state="M"/>
    <connection from="EC" to="CS" fromLane="1" toLane="1" shape="1.400,0.350 -0.350,-1.400" via=":C_3_0" dir="l" state="="/>
    <connection from="NC" to="CS" fromLane="0" toLane="0" via=":C_0_0" dir="s" state="M"/>
    <connection from="NC" to="CE" fromLane="1" toLane="1" shape="-0.350,1.400 1.400,-0.350" via=":C_1_0" dir="l" state="="/>
    <connection from="SC" to="CE" fromLane="0" toLane="0" via=":C_4_0" dir="r" state="M"/>
    <connection from="SC" to="CN" fromLane="1" toLane="1" via=":C_5_0" dir="s" state="="/>

    <connection from=":C_0" to="CS" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_1" to="CE" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_2" to="CN" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_3" to="CS" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_4" to="CE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_5" to="CN" fromLane="0" toLane="1" dir="s" state="M"/>

</net>
