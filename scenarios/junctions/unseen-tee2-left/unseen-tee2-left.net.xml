<?xml version="1.0" encoding="UTF-8"?>

<!-- built by netconvert from unseen-tee2-left.netccfg -->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.500" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.000,0.000" convBoundary="0.000,-12.100,12.100,12.100" origBoundary="-2.100,-12.100,12.100,12.100" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="1.500" length="4.200" width="0.700" shape="-1.750,2.100 -1.750,-2.100"/>
        <lane id=":C_0_1" index="1" speed="1.500" length="4.200" width="0.700" shape="-1.050,2.100 -1.050,-2.100"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="1.500" length="3.465" width="0.700" shape="-0.350,2.100 2.100,-0.350"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="1.500" length="3.465" width="0.700" shape="2.100,0.350 -0.350,-2.100"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="1.500" length="4.200" width="0.700" shape="1.050,-2.100 1.050,2.100"/>
        <lane id=":C_4_1" index="1" speed="1.500" length="4.200" width="0.700" shape="0.350,-2.100 0.350,2.100"/>
    </edge>

    <edge id="CE" from="C" to="E_out" priority="-1">
        <lane id="CE_0" index="0" speed="1.500" length="7.000" width="0.700" shape="2.100,-0.350 9.100,-0.350"/>
    </edge>
    <edge id="CN" from="C" to="N_out" priority="-1">
        <lane id="CN_0" index="0" speed="1.500" length="7.000" width="0.700" shape="1.050,2.100 1.050,9.100"/>
        <lane id="CN_1" index="1" speed="1.500" length="7.000" width="0.700" shape="0.350,2.100 0.350,9.100"/>
    </edge>
    <edge id="CS" from="C" to="S_out" priority="-1">
        <lane id="CS_0" index="0" speed="1.500" length="7.000" width="0.700" shape="-1.750,-2.100 -1.750,-9.100"/>
        <lane id="CS_1" index="1" speed="1.500" length="7.000" width="0.700" shape="-1.050,-2.100 -1.050,-9.100"/>
        <lane id="CS_2" index="2" speed="1.500" length="7.000" width="0.700" shape="-0.350,-2.100 -0.350,-9.100"/>
    </edge>
    <edge id="EC" from="E_in" to="C" priority="-1">
        <lane id="EC_0" index="0" speed="1.500" length="10.000" width="0.700" shape="12.100,0.350 2.100,0.350"/>
    </edge>
    <edge id="NC" from="N_in" to="C" priority="-1">
        <lane id="NC_0" index="0" speed="1.500" length="10.000" width="0.700" shape="-1.750,12.100 -1.750,2.100"/>
        <lane id="NC_1" index="1" speed="1.500" length="10.000" width="0.700" shape="-1.050,12.100 -1.050,2.100"/>
        <lane id="NC_2" index="2" speed="1.500" length="10.000" width="0.700" shape="-0.350,12.100 -0.350,2.100"/>
    </edge>
    <edge id="SC" from="S_in" to="C" priority="-1">
        <lane id="SC_0" index="0" speed="1.500" length="10.000" width="0.700" shape="1.050,-12.100 1.050,-2.100"/>
        <lane id="SC_1" index="1" speed="1.500" length="10.000" width="0.700" shape="0.350,-12.100 0.350,-2.100"/>
    </edge>

    <junction id="C" type="right_before_left" x="0.000" y="0.000" incLanes="NC_0 NC_1 NC_2 EC_0 SC_0 SC_1" intLanes=":C_0_0 :C_0_1 :C_2_0 :C_3_0 :C_4_0 :C_4_1" shape="-2.100,-2.100 2.100,-2.100 2.100,2.100 -2.100,2.100" customShape="1">
        <request index="0" response="000000" foes="000000" cont="0"/>
        <request index="1" response="000000" foes="000000" cont="0"/>
        <request index="2" response="110000" foes="111000" cont="0"/>
        <request index="3" response="000100" foes="110100" cont="0"/>
        <request index="4" response="001000" foes="001100" cont="0"/>
        <request index="5" response="001000" foes="001100" cont="0"/>
    </junction>
    <junction id="E_in" type="dead_end" x="12.100" y="0.000" incLanes="" intLanes="" shape="12.100,0.000 12.100,0.700"/>
    <junction id="E_out" type="dead_end" x="9.100" y="0.000" incLanes="CE_0" intLanes="" shape="9.100,-0.700 9.100,0.000"/>
    <junction id="N_in" type="dead_end" x="0.000" y="12.100" incLanes="" intLanes="" shape="0.000,12.100 -2.100,12.100"/>
    <junction id="N_out" type="dead_end" x="0.000" y="9.100" incLanes="CN_0 CN_1" intLanes="" shape="1.400,9.100 0.000,9.100"/>
    <junction id="S_in" type="dead_end" x="0.000" y="-12.100" incLanes="" intLanes="" shape="0.000,-12.100 1.400,-12.100"/>
    <junction id="S_out" type="dead_end" x="0.000" y="-9.100" incLanes="CS_0 CS_1 CS_2" intLanes="" shape="-2.100,-9.100 0.000,-9.100"/>

    <connection from="EC" to="CS" fromLane="0" toLane="2" shape="2.100,0.350 -0.350,-2.100" via=":C_3_0" dir="l" state="="/>
    <connection from="NC" to="CS" fromLane="0" toLane="0" via=":C_0_0" dir="s" state="M"/>
    <connection from="NC" to="CS" fromLane="1" toLane="1" via=":C_0_1" dir="s" state="M"/>
    <connection from="NC" to="CE" fromLane="2" toLane="0" shape="-0.350,2.100 2.100,-0.350" via=":C_2_0" dir="l" state="="/>
    <connection from="SC" to="CN" fromLane="0" toLane="0" via=":C_4_0" dir="s" state="="/>
    <connection from="SC" to="CN" fromLane="1" toLane="1" via=":C_4_1" dir="s" state="="/>

    <connection from=":C_0" to="CS" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_0" to="CS" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_2" to="CE" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_3" to="CS" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_4" to="CN" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_4" to="CN" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
