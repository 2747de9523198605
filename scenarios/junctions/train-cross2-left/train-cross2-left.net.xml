<?xml version="1.0" encoding="UTF-8"?>

<!-- built by netconvert from train-cross2-left.netccfg -->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.500" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.000,0.000" convBoundary="-9.400,-9.400,9.400,9.400" origBoundary="-9.400,-9.400,9.400,9.400" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="1.500" length="4.800" width="0.800" shape="-2.000,2.400 -2.000,-2.400"/>
        <lane id=":C_0_1" index="1" speed="1.500" length="4.800" width="0.800" shape="-1.200,2.400 -1.200,-2.400"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="1.500" length="3.960" width="0.800" shape="-0.400,2.400 2.400,-0.400"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="1.500" length="4.800" width="0.800" shape="2.400,2.000 -2.400,2.000"/>
        <lane id=":C_3_1" index="1" speed="1.500" length="4.800" width="0.800" shape="2.400,1.200 -2.400,1.200"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="1.500" length="3.960" width="0.800" shape="2.400,0.400 -0.400,-2.400"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="1.500" length="4.800" width="0.800" shape="2.000,-2.400 2.000,2.400"/>
        <lane id=":C_6_1" index="1" speed="1.500" length="4.800" width="0.800" shape="1.200,-2.400 1.200,2.400"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="1.500" length="3.960" width="0.800" shape="0.400,-2.400 -2.400,0.400"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="1.500" length="4.800" width="0.800" shape="-2.400,-2.000 2.400,-2.000"/>
        <lane id=":C_9_1" index="1" speed="1.500" length="4.800" width="0.800" shape="-2.400,-1.200 2.400,-1.200"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="1.500" length="3.960" width="0.800" shape="-2.400,-0.400 0.400,2.400"/>
    </edge>

    <edge id="CE" from="C" to="E_out" priority="-1">
        <lane id="CE_0" index="0" speed="1.500" length="7.000" width="0.800" shape="2.400,-2.000 9.400,-2.000"/>
        <lane id="CE_1" index="1" speed="1.500" length="7.000" width="0.800" shape="2.400,-1.200 9.400,-1.200"/>
        <lane id="CE_2" index="2" speed="1.500" length="7.000" width="0.800" shape="2.400,-0.400 9.400,-0.400"/>
    </edge>
    <edge id="CN" from="C" to="N_out" priority="-1">
        <lane id="CN_0" index="0" speed="1.500" length="7.000" width="0.800" shape="2.000,2.400 2.000,9.400"/>
        <lane id="CN_1" index="1" speed="1.500" length="7.000" width="0.800" shape="1.200,2.400 1.200,9.400"/>
        <lane id="CN_2" index="2" speed="1.500" length="7.000" width="0.800" shape="0.400,2.400 0.400,9.400"/>
    </edge>
    <edge id="CS" from="C" to="S_out" priority="-1">
        <lane id="CS_0" index="0" speed="1.500" length="7.000" width="0.800" shape="-2.000,-2.400 -2.000,-9.400"/>
        <lane id="CS_1" index="1" speed="1.500" length="7.000" width="0.800" shape="-1.200,-2.400 -1.200,-9.400"/>
        <lane id="CS_2" index="2" speed="1.500" length="7.000" width="0.800" shape="-0.400,-2.400 -0.400,-9.400"/>
    </edge>
    <edge id="CW" from="C" to="W_out" priority="-1">
        <lane id="CW_0" index="0" speed="1.500" length="7.000" width="0.800" shape="-2.400,2.000 -9.400,2.000"/>
        <lane id="CW_1" index="1" speed="1.500" length="7.000" width="0.800" shape="-2.400,1.200 -9.400,1.200"/>
        <lane id="CW_2" index="2" speed="1.500" length="7.000" width="0.800" shape="-2.400,0.400 -9.400,0.400"/>
    </edge>
    <edge id="EC" from="E_in" to="C" priority="-1">
        <lane id="EC_0" index="0" speed="1.500" length="7.000" width="0.800" shape="9.400,2.000 2.400,2.000"/>
        <lane id="EC_1" index="1" speed="1.500" length="7.000" width="0.800" shape="9.400,1.200 2.400,1.200"/>
        <lane id="EC_2" index="2" speed="1.500" length="7.000" width="0.800" shape="9.400,0.400 2.400,0.400"/>
    </edge>
    <edge id="NC" from="N_in" to="C" priority="-1">
        <lane id="NC_0" index="0" speed="1.500" length="7.000" width="0.800" shape="-2.000,9.400 -2.000,2.400"/>
        <lane id="NC_1" index="1" speed="1.500" length="7.000" width="0.800" shape="-1.200,9.400 -1.200,2.400"/>
        <lane id="NC_2" index="2" speed="1.500" length="7.000" width="0.800" shape="-0.400,9.400 -0.400,2.400"/>
    </edge>
    <edge id="SC" from="S_in" to="C" priority="-1">
        <lane id="SC_0" index="0" speed="1.500" length="7.000" width="0.800" shape="2.000,-9.400 2.000,-2.400"/>
        <lane id="SC_1" index="1" speed="1.500" length="7.000" width="0.800" shape="1.200,-9.400 1.200,-2.400"/>
        <lane id="SC_2" index="2" speed="1.500" length="7.000" width="0.800" shape="0.400,-9.400 0.400,-2.400"/>
    </edge>
    <edge id="WC" from="W_in" to="C" priority="-1">
        <lane id="WC_0" index="0" speed="1.500" length="7.000" width="0.800" shape="-9.400,-2.000 -2.400,-2.000"/>
        <lane id="WC_1" index="1" speed="1.500" length="7.000" width="0.800" shape="-9.400,-1.200 -2.400,-1.200"/>
        <lane id="WC_2" index="2" speed="1.500" length="7.000" width="0.800" shape="-9.400,-0.400 -2.400,-0.400"/>
    </edge>

    <junction id="C" type="right_before_left" x="0.000" y="0.000" incLanes="NC_0 NC_1 NC_2 EC_0 EC_1 EC_2 SC_0 SC_1 SC_2 WC_0 WC_1 WC_2" intLanes=":C_0_0 :C_0_1 :C_2_0 :C_3_0 :C_3_1 :C_5_0 :C_6_0 :C_6_1 :C_8_0 :C_9_0 :C_9_1 :C_11_0" shape="-2.400,-2.400 2.400,-2.400 2.400,2.400 -2.400,2.400" customShape="1">
        <request index="0"  response="111000000000" foes="111100011000" cont="0"/>
        <request index="1"  response="111000000000" foes="111100011000" cont="0"/>
        <request index="2"  response="100011000000" foes="100011111000" cont="0"/>
        <request index="3"  response="000000000111" foes="100011000111" cont="0"/>
        <request index="4"  response="000000000111" foes="100011000111" cont="0"/>
        <request index="5"  response="011000000100" foes="011111000100" cont="0"/>
        <request index="6"  response="000000111000" foes="011000111100" cont="0"/>
        <request index="7"  response="000000111000" foes="011000111100" cont="0"/>
        <request index="8"  response="000000100011" foes="111000100011" cont="0"/>
        <request index="9"  response="000111000000" foes="000111100011" cont="0"/>
        <request index="10" response="000111000000" foes="000111100011" cont="0"/>
        <request index="11" response="000100011000" foes="000100011111" cont="0"/>
    </junction>
    <junction id="E_in" type="dead_end" x="9.400" y="0.000" incLanes="" intLanes="" shape="9.400,0.000 9.400,2.400"/>
    <junction id="E_out" type="dead_end" x="9.400" y="0.000" incLanes="CE_0 CE_1 CE_2" intLanes="" shape="9.400,-2.400 9.400,0.000"/>
    <junction id="N_in" type="dead_end" x="0.000" y="9.400" incLanes="" intLanes="" shape="0.000,9.400 -2.400,9.400"/>
    <junction id="N_out" type="dead_end" x="0.000" y="9.400" incLanes="CN_0 CN_1 CN_2" intLanes="" shape="2.400,9.400 0.000,9.400"/>
    <junction id="S_in" type="dead_end" x="0.000" y="-9.400" incLanes="" intLanes="" shape="0.000,-9.400 2.400,-9.400"/>
    <junction id="S_out" type="dead_end" x="0.000" y="-9.400" incLanes="CS_0 CS_1 CS_2" intLanes="" shape="-2.400,-9.400 0.000,-9.400"/>
    <junction id="W_in" type="dead_end" x="-9.400" y="0.000" incLanes="" intLanes="" shape="-9.400,0.000 -9.400,-2.400"/>
    <junction id="W_out" type="dead_end" x="-9.400" y="0.000" incLanes="CW_0 CW_1 CW_2" intLanes="" shape="-9.400,2.400 -9.400,0.000"/>

    <connection from="EC" to="CW" fromLane="0" toLane="0" via=":C_3_0" dir="s" state="="/>
    <connection from="EC" to="CW" fromLane="1" toLane="1" via=":C_3_1" dir="s" state="="/>
    <connection from="EC" to="CS" fromLane="2" toLane="2" shape="2.400,0.400 -0.400,-2.400" via=":C_5_0" dir="l" state="="/>
    <connection from="NC" to="CS" fromLane="0" toLane="0" via=":C_0_0" dir="s" state="="/>
    <connection from="NC" to="CS" fromLane="1" toLane="1" via=":C_0_1" dir="s" state="="/>
    <connection from="NC" to="CE" fromLane="2" toLane="2" shape="-0.400,2.400 2.400,-0.400" via=":C_2_0" dir="l" state="="/>
    <connection from="SC" to="CN" fromLane="0" toLane="0" via=":C_6_0" dir="s" state="="/>
    <connection from="SC" to="CN" fromLane="1" toLane="1" via=":C_6_1" dir="s" state="="/>
    <connection from="SC" to="CW" fromLane="2" toLane="2" shape="0.400,-2.400 -2.400,0.400" via=":C_8_0" dir="l" state="="/>
    <connection from="WC" to="CE" fromLane="0" toLane="0" via=":C_9_0" dir="s" state="="/>
    <connection from="WC" to="CE" fromLane="1" toLane="1" via=":C_9_1" dir="s" state="="/>
    <connection from="WC" to="CN" fromLane="2" toLane="2" shape="-2.400,-0.400 0.400,2.400" via=":C_11_0" dir="l" state="="/>

    <connection from=":C_0" to="CS" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_0" to="CS" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_2" to="CE" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_3" to="CW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_3" to="CW" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_5" to="CS" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_6" to="CN" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_6" to="CN" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_8" to="CW" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_9" to="CE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_9" to="CE" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_11" to="CN" fromLane="0" toLane="2" dir="l" state="M"/>

</net>
