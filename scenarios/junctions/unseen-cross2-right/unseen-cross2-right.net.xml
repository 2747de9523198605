<?xml version="1.0" encoding="UTF-8"?>

<!-- built by netconvert from unseen-cross2-right.netccfg -->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.500" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.000,0.000" convBoundary="-10.250,-10.250,10.250,10.250" origBoundary="-10.250,-10.250,10.250,10.250" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="1.500" length="0.605" width="0.750" shape="-1.875,2.250 -1.898,2.086 -1.969,1.969 -2.086,1.898 -2.250,1.875"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="1.500" length="4.500" width="0.750" shape="-1.125,2.250 -1.125,-2.250"/>
        <lane id=":C_1_1" index="1" speed="1.500" length="4.500" width="0.750" shape="-0.375,2.250 -0.375,-2.250"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="1.500" length="0.605" width="0.750" shape="2.250,1.875 2.086,1.898 1.969,1.969 1.898,2.086 1.875,2.250"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="1.500" length="4.500" width="0.750" shape="2.250,1.125 -2.250,1.125"/>
        <lane id=":C_4_1" index="1" speed="1.500" length="4.500" width="0.750" shape="2.250,0.375 -2.250,0.375"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="1.500" length="0.605" width="0.750" shape="1.875,-2.250 1.898,-2.086 1.969,-1.969 2.086,-1.898 2.250,-1.875"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="1.500" length="4.500" width="0.750" shape="1.125,-2.250 1.125,2.250"/>
        <lane id=":C_7_1" index="1" speed="1.500" length="4.500" width="0.750" shape="0.375,-2.250 0.375,2.250"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="1.500" length="0.605" width="0.750" shape="-2.250,-1.875 -2.086,-1.898 -1.969,-1.969 -1.898,-2.086 -1.875,-2.250"/>
    </edge>
    <edge id=":C_10" function="internal">
        <lane id=":C_10_0" index="0" speed="1.500" length="4.500" width="0.750" shape="-2.250,-1.125 2.250,-1.125"/>
        <lane id=":C_10_1" index="1" speed="1.500" length="4.500" width="0.750" shape="-2.250,-0.375 2.250,-0.375"/>
    </edge>

    <edge id="CE" from="C" to="E_out" priority="-1">
        <lane id="CE_0" index="0" speed="1.500" length="8.000" width="0.750" shape="2.250,-1.875 10.250,-1.875"/>
        <lane id="CE_1" index="1" speed="1.500" length="8.000" width="0.750" shape="2.250,-1.125 10.250,-1.125"/>
        <lane id="CE_2" index="2" speed="1.500" length="8.000" width="0.750" shape="2.250,-0.375 10.250,-0.375"/>
    </edge>
    <edge id="CN" from="C" to="N_out" priority="-1">
        <lane id="CN_0" index="0" speed="1.500" length="8.000" width="0.750" shape="1.875,2.250 1.875,10.250"/>
        <lane id="CN_1" index="1" speed="1.500" length="8.000" width="0.750" shape="1.125,2.250 1.125,10.250"/>
        <lane id="CN_2" index="2" speed="1.500" length="8.000" width="0.750" shape="0.375,2.250 0.375,10.250"/>
    </edge>
    <edge id="CS" from="C" to="S_out" priority="-1">
        <lane id="CS_0" index="0" speed="1.500" length="8.000" width="0.750" shape="-1.875,-2.250 -1.875,-10.250"/>
        <lane id="CS_1" index="1" speed="1.500" length="8.000" width="0.750" shape="-1.125,-2.250 -1.125,-10.250"/>
        <lane id="CS_2" index="2" speed="1.500" length="8.000" width="0.750" shape="-0.375,-2.250 -0.375,-10.250"/>
    </edge>
    <edge id="CW" from="C" to="W_out" priority="-1">
        <lane id="CW_0" index="0" speed="1.500" length="8.000" width="0.750" shape="-2.250,1.875 -10.250,1.875"/>
        <lane id="CW_1" index="1" speed="1.500" length="8.000" width="0.750" shape="-2.250,1.125 -10.250,1.125"/>
        <lane id="CW_2" index="2" speed="1.500" length="8.000" width="0.750" shape="-2.250,0.375 -10.250,0.375"/>
    </edge>
    <edge id="EC" from="E_in" to="C" priority="-1">
        <lane id="EC_0" index="0" speed="1.500" length="6.000" width="0.750" shape="8.250,1.875 2.250,1.875"/>
        <lane id="EC_1" index="1" speed="1.500" length="6.000" width="0.750" shape="8.250,1.125 2.250,1.125"/>
        <lane id="EC_2" index="2" speed="1.500" length="6.000" width="0.750" shape="8.250,0.375 2.250,0.375"/>
    </edge>
    <edge id="NC" from="N_in" to="C" priority="-1">
        <lane id="NC_0" index="0" speed="1.500" length="6.000" width="0.750" shape="-1.875,8.250 -1.875,2.250"/>
        <lane id="NC_1" index="1" speed="1.500" length="6.000" width="0.750" shape="-1.125,8.250 -1.125,2.250"/>
        <lane id="NC_2" index="2" speed="1.500" length="6.000" width="0.750" shape="-0.375,8.250 -0.375,2.250"/>
    </edge>
    <edge id="SC" from="S_in" to="C" priority="-1">
        <lane id="SC_0" index="0" speed="1.500" length="6.000" width="0.750" shape="1.875,-8.250 1.875,-2.250"/>
        <lane id="SC_1" index="1" speed="1.500" length="6.000" width="0.750" shape="1.125,-8.250 1.125,-2.250"/>
        <lane id="SC_2" index="2" speed="1.500" length="6.000" width="0.750" shape="0.375,-8.250 0.375,-2.250"/>
    </edge>
    <edge id="WC" from="W_in" to="C" priority="-1">
        <lane id="WC_0" index="0" speed="1.500" length="6.000" width="0.750" shape="-8.250,-1.875 -2.250,-1.875"/>
        <lane id="WC_1" index="1" speed="1.500" length="6.000" width="0.750" shape="-8.250,-1.125 -2.250,-1.125"/>
        <lane id="WC_2" index="2" speed="1.500" length="6.000" width="0.750" shape="-8.250,-0.375 -2.250,-0.375"/>
    </edge>

    <junction id="C" type="right_before_left" x="0.000" y="0.000" incLanes="NC_0 NC_1 NC_2 EC_0 EC_1 EC_2 SC_0 SC_1 SC_2 WC_0 WC_1 WC_2" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_3_0 :C_4_0 :C_4_1 :C_6_0 :C_7_0 :C_7_1 :C_9_0 :C_10_0 :C_10_1" shape="-2.250,-2.250 2.250,-2.250 2.250,2.250 -2.250,2.250" customShape="1">
        <request index="0"  response="000000000000" foes="000000000000" cont="0"/>
        <request index="1"  response="110000000000" foes="110000110000" cont="0"/>
        <request index="2"  response="110000000000" foes="110000110000" cont="0"/>
        <request index="3"  response="000000000000" foes="000000000000" cont="0"/>
        <request index="4"  response="000000000110" foes="000110000110" cont="0"/>
        <request index="5"  response="000000000110" foes="000110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="000000000000" cont="0"/>
        <request index="7"  response="000000110000" foes="110000110000" cont="0"/>
        <request index="8"  response="000000110000" foes="110000110000" cont="0"/>
        <request index="9"  response="000000000000" foes="000000000000" cont="0"/>
        <request index="10" response="000110000000" foes="000110000110" cont="0"/>
        <request index="11" response="000110000000" foes="000110000110" cont="0"/>
    </junction>
    <junction id="E_in" type="dead_end" x="8.250" y="0.000" incLanes="" intLanes="" shape="8.250,0.000 8.250,2.250"/>
    <junction id="E_out" type="dead_end" x="10.250" y="0.000" incLanes="CE_0 CE_1 CE_2" intLanes="" shape="10.250,-2.250 10.250,0.000"/>
    <junction id="N_in" type="dead_end" x="0.000" y="8.250" incLanes="" intLanes="" shape="0.000,8.250 -2.250,8.250"/>
    <junction id="N_out" type="dead_end" x="0.000" y="10.250" incLanes="CN_0 CN_1 CN_2" intLanes="" shape="2.250,10.250 0.000,10.250"/>
    <junction id="S_in" type="dead_end" x="0.000" y="-8.250" incLanes="" intLanes="" shape="0.000,-8.250 2.250,-8.250"/>
    <junction id="S_out" type="dead_end" x="0.000" y="-10.250" incLanes="CS_0 CS_1 CS_2" intLanes="" shape="-2.250,-10.250 0.000,-10.250"/>
    <junction id="W_in" type="dead_end" x="-8.250" y="0.000" incLanes="" intLanes="" shape="-8.250,0.000 -8.250,-2.250"/>
    <junction id="W_out" type="dead_end" x="-10.250" y="0.000" incLanes="CW_0 CW_1 CW_2" intLanes="" shape="-10.250,2.250 -10.250,0.000"/>

    <connection from="EC" to="CN" fromLane="0" toLane="0" via=":C_3_0" dir="r" state="M"/>
    <connection from="EC" to="CW" fromLane="1" toLane="1" via=":C_4_0" dir="s" state="="/>
    <connection from="EC" to="CW" fromLane="2" toLane="2" via=":C_4_1" dir="s" state="="/>
    <connection from="NC" to="CW" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="M"/>
    <connection from="NC" to="CS" fromLane="1" toLane="1" via=":C_1_0" dir="s" state="="/>
    <connection from="NC" to="CS" fromLane="2" toLane="2" via=":C_1_1" dir="s" state="="/>
    <connection from="SC" to="CE" fromLane="0" toLane="0" via=":C_6_0" dir="r" state="M"/>
    <connection from="SC" to="CN" fromLane="1" toLane="1" via=":C_7_0" dir="s" state="="/>
    <connection from="SC" to="CN" fromLane="2" toLane="2" via=":C_7_1" dir="s" state="="/>
    <connection from="WC" to="CS" fromLane="0" toLane="0" via=":C_9_0" dir="r" state="M"/>
    <connection from="WC" to="CE" fromLane="1" toLane="1" via=":C_10_0" dir="s" state="="/>
    <connection from="WC" to="CE" fromLane="2" toLane="2" via=":C_10_1" dir="s" state="="/>

    <connection from=":C_0" to="CW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="CS" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_1" to="CS" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":C_3" to="CN" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_4" to="CW" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_4" to="CW" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":C_6" to="CE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_7" to="CN" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_7" to="CN" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":C_9" to="CS" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_10" to="CE" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_10" to="CE" fromLane="1" toLane="2" dir="s" state="M"/>

</net>
