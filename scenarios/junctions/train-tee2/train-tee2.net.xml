<?xml version="1.0" encoding="UTF-8"?>

<!-- built by netconvert from train-tee2.netccfg -->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.500" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.000,0.000" convBoundary="0.000,-7.400,0.000,7.400" origBoundary="-1.400,-7.400,1.400,7.400" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="1.500" length="2.800" width="0.700" shape="-1.050,1.400 -1.050,-1.400"/>
        <lane id=":C_0_1" index="1" speed="1.500" length="2.800" width="0.700" shape="-0.350,1.400 -0.350,-1.400"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="1.500" length="2.800" width="0.700" shape="1.050,-1.400 1.050,1.400"/>
        <lane id=":C_2_1" index="1" speed="1.500" length="2.800" width="0.700" shape="0.350,-1.400 0.350,1.400"/>
    </edge>

    <edge id="CN" from="C" to="N_out" priority="-1">
        <lane id="CN_0" index="0" speed="1.500" length="6.000" width="0.700" shape="1.050,1.400 1.050,7.400"/>
        <lane id="CN_1" index="1" speed="1.500" length="6.000" width="0.700" shape="0.350,1.400 0.350,7.400"/>
    </edge>
    <edge id="CS" from="C" to="S_out" priority="-1">
        <lane id="CS_0" index="0" speed="1.500" length="6.000" width="0.700" shape="-1.050,-1.400 -1.050,-7.400"/>
        <lane id="CS_1" index="1" speed="1.500" length="6.000" width="0.700" shape="-0.350,-1.400 -0.350,-7.400"/>
    </edge>
    <edge id="NC" from="N_in" to="C" priority="-1">
        <lane id="NC_0" index="0" speed="1.500" length="5.000" width="0.700" shape="-1.050,6.400 -1.050,1.400"/>
        <lane id="NC_1" index="1" speed="1.500" length="5.000" width="0.700" shape="-0.350,6.400 -0.350,1.400"/>
    </edge>
    <edge id="SC" from="S_in" to="C" priority="-1">
        <lane id="SC_0" index="0" speed="1.500" length="5.000" width="0.700" shape="1.050,-6.400 1.050,-1.400"/>
        <lane id="SC_1" index="1" speed="1.500" length="5.000" width="0.700" shape="0.350,-6.400 0.350,-1.400"/>
    </edge>

    <junction id="C" type="right_before_left" x="0.000" y="0.000" incLanes="NC_0 NC_1 SC_0 SC_1" intLanes=":C_0_0 :C_0_1 :C_2_0 :C_2_1" shape="-1.400,-1.400 1.400,-1.400 1.400,1.400 -1.400,1.400" customShape="1">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="N_in" type="dead_end" x="0.000" y="6.400" incLanes="" intLanes="" shape="0.000,6.400 -1.400,6.400"/>
    <junction id="N_out" type="dead_end" x="0.000" y="7.400" incLanes="CN_0 CN_1" intLanes="" shape="1.400,7.400 0.000,7.400"/>
    <junction id="S_in" type="dead_end" x="0.000" y="-6.400" incLanes="" intLanes="" shape="0.000,-6.400 1.400,-6.400"/>
    <junction id="S_out" type="dead_end" x="0.000" y="-7.400" incLanes="CS_0 CS_1" intLanes="" shape="-1.400,-7.400 0.000,-7.400"/>

    <connection from="NC" to="CS" fromLane="0" toLane="0" via=":C_0_0" dir="s" state="M"/>
    <connection from="NC" to="CS" fromLane="1" toLane="1" via=":C_0_1" dir="s" state="M"/>
    <connection from="SC" to="CN" fromLane="0" toLane="0" via=":C_2_0" dir="s" state="M"/>
    <connection from="SC" to="CN" fromLane="1" toLane="1" via=":C_2_1" dir="s" state="M"/>

    <connection from=":C_0" to="CS" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_0" to="CS" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_2" to="CN" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_2" to="CN" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
