<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13T06:40:24.388591+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="sumo_nets/street/street.nod.xml"/>
        <edge-files value="sumo_nets/street/street.edg.xml"/>
        <connection-files value="sumo_nets/street/street.con.xml"/>
    </input>

    <output>
        <output-file value="sumo_nets/street/street.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,400.00,0.00" origBoundary="0.00,0.00,400.00,0.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" disallow="pedestrian" speed="13.89" length="4.00" shape="202.00,4.80 198.00,4.80"/>
        <lane id=":C_0_1" index="1" disallow="pedestrian" speed="13.89" length="4.00" shape="202.00,1.60 198.00,1.60"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" disallow="pedestrian" speed="13.89" length="4.00" shape="198.00,-4.80 202.00,-4.80"/>
        <lane id=":C_2_1" index="1" disallow="pedestrian" speed="13.89" length="4.00" shape="198.00,-1.60 202.00,-1.60"/>
    </edge>
    <edge id=":C_c0" function="crossing" crossingEdges="C2W W2C">
        <lane id=":C_c0_0" index="0" allow="pedestrian" speed="2.78" length="12.80" width="4.00" shape="200.00,6.40 200.00,-6.40" outlineShape="198.00,6.50 198.00,-6.50 202.00,-7.40 202.00,-8.40 198.00,-8.40 198.00,-6.40 202.00,-6.40 202.00,6.40"/>
    </edge>
    <edge id=":C_w0" function="walkingarea">
        <lane id=":C_w0_0" index="0" allow="pedestrian" speed="2.78" length="2.82" width="4.00" shape="202.00,6.40 198.00,6.40 198.00,8.40 202.00,8.40 202.00,6.40"/>
    </edge>
    <edge id=":C_w1" function="walkingarea">
        <lane id=":C_w1_0" index="0" allow="pedestrian" speed="2.78" length="2.82" width="4.00" shape="202.00,-6.40 202.00,-8.40 198.00,-8.40 198.00,-6.40 202.00,-6.40"/>
    </edge>
    <edge id=":D_0" function="internal">
        <lane id=":D_0_0" index="0" disallow="pedestrian" speed="13.89" length="4.00" shape="302.00,4.80 298.00,4.80"/>
        <lane id=":D_0_1" index="1" disallow="pedestrian" speed="13.89" length="4.00" shape="302.00,1.60 298.00,1.60"/>
    </edge>
    <edge id=":D_2" function="internal">
        <lane id=":D_2_0" index="0" disallow="pedestrian" speed="13.89" length="4.00" shape="298.00,-4.80 302.00,-4.80"/>
        <lane id=":D_2_1" index="1" disallow="pedestrian" speed="13.89" length="4.00" shape="298.00,-1.60 302.00,-1.60"/>
    </edge>
    <edge id=":D_c0" function="crossing" crossingEdges="D2C C2D">
        <lane id=":D_c0_0" index="0" allow="pedestrian" speed="2.78" length="12.80" width="4.00" shape="300.00,6.40 300.00,-6.40" outlineShape="298.00,6.50 298.00,-6.50 302.00,-7.40 302.00,-8.40 298.00,-8.40 298.00,-6.40 302.00,-6.40 302.00,6.40"/>
    </edge>
    <edge id=":D_w0" function="walkingarea">
        <lane id=":D_w0_0" index="0" allow="pedestrian" speed="2.78" length="2.82" width="4.00" shape="302.00,6.40 298.00,6.40 298.00,8.40 302.00,8.40 302.00,6.40"/>
    </edge>
    <edge id=":D_w1" function="walkingarea">
        <lane id=":D_w1_0" index="0" allow="pedestrian" speed="2.78" length="2.82" width="4.00" shape="302.00,-6.40 302.00,-8.40 298.00,-8.40 298.00,-6.40 302.00,-6.40"/>
    </edge>
    <edge id=":E_w0" function="walkingarea">
        <lane id=":E_w0_0" index="0" allow="pedestrian" speed="2.78" length="14.80" width="2.00" shape="400.00,6.40 400.00,8.40 400.00,-8.40 400.00,-6.40"/>
    </edge>
    <edge id=":W_w0" function="walkingarea">
        <lane id=":W_w0_0" index="0" allow="pedestrian" speed="2.78" length="14.80" width="2.00" shape="0.00,-6.40 0.00,-8.40 0.00,8.40 0.00,6.40"/>
    </edge>

    <edge id="C2D" from="C" to="D" priority="-1">
        <lane id="C2D_0" index="0" allow="pedestrian" speed="13.89" length="96.00" width="2.00" shape="202.00,-7.40 298.00,-7.40"/>
        <lane id="C2D_1" index="1" disallow="pedestrian" speed="13.89" length="96.00" shape="202.00,-4.80 298.00,-4.80"/>
        <lane id="C2D_2" index="2" disallow="pedestrian" speed="13.89" length="96.00" shape="202.00,-1.60 298.00,-1.60"/>
    </edge>
    <edge id="C2W" from="C" to="W" priority="-1">
        <lane id="C2W_0" index="0" allow="pedestrian" speed="13.89" length="198.00" width="2.00" shape="198.00,7.40 0.00,7.40"/>
        <lane id="C2W_1" index="1" disallow="pedestrian" speed="13.89" length="198.00" shape="198.00,4.80 0.00,4.80"/>
        <lane id="C2W_2" index="2" disallow="pedestrian" speed="13.89" length="198.00" shape="198.00,1.60 0.00,1.60"/>
    </edge>
    <edge id="D2C" from="D" to="C" priority="-1">
        <lane id="D2C_0" index="0" allow="pedestrian" speed="13.89" length="96.00" width="2.00" shape="298.00,7.40 202.00,7.40"/>
        <lane id="D2C_1" index="1" disallow="pedestrian" speed="13.89" length="96.00" shape="298.00,4.80 202.00,4.80"/>
        <lane id="D2C_2" index="2" disallow="pedestrian" speed="13.89" length="96.00" shape="298.00,1.60 202.00,1.60"/>
    </edge>
    <edge id="D2E" from="D" to="E" priority="-1">
        <lane id="D2E_0" index="0" allow="pedestrian" speed="13.89" length="98.00" width="2.00" shape="302.00,-7.40 400.00,-7.40"/>
        <lane id="D2E_1" index="1" disallow="pedestrian" speed="13.89" length="98.00" shape="302.00,-4.80 400.00,-4.80"/>
        <lane id="D2E_2" index="2" disallow="pedestrian" speed="13.89" length="98.00" shape="302.00,-1.60 400.00,-1.60"/>
    </edge>
    <edge id="E2D" from="E" to="D" priority="-1">
        <lane id="E2D_0" index="0" allow="pedestrian" speed="13.89" length="98.00" width="2.00" shape="400.00,7.40 302.00,7.40"/>
        <lane id="E2D_1" index="1" disallow="pedestrian" speed="13.89" length="98.00" shape="400.00,4.80 302.00,4.80"/>
        <lane id="E2D_2" index="2" disallow="pedestrian" speed="13.89" length="98.00" shape="400.00,1.60 302.00,1.60"/>
    </edge>
    <edge id="W2C" from="W" to="C" priority="-1">
        <lane id="W2C_0" index="0" allow="pedestrian" speed="13.89" length="198.00" width="2.00" shape="0.00,-7.40 198.00,-7.40"/>
        <lane id="W2C_1" index="1" disallow="pedestrian" speed="13.89" length="198.00" shape="0.00,-4.80 198.00,-4.80"/>
        <lane id="W2C_2" index="2" disallow="pedestrian" speed="13.89" length="198.00" shape="0.00,-1.60 198.00,-1.60"/>
    </edge>

    <junction id="C" type="priority" x="200.00" y="0.00" incLanes="D2C_0 D2C_1 D2C_2 W2C_0 W2C_1 W2C_2 :C_w0_0" intLanes=":C_0_0 :C_0_1 :C_2_0 :C_2_1 :C_c0_0" shape="202.00,8.40 202.00,-8.40 198.00,-8.40 198.00,8.40">
        <request index="0" response="10000" foes="10000" cont="0"/>
        <request index="1" response="10000" foes="10000" cont="0"/>
        <request index="2" response="10000" foes="10000" cont="0"/>
        <request index="3" response="10000" foes="10000" cont="0"/>
        <request index="4" response="00000" foes="01111" cont="0"/>
    </junction>
    <junction id="D" type="priority" x="300.00" y="0.00" incLanes="E2D_0 E2D_1 E2D_2 C2D_0 C2D_1 C2D_2 :D_w0_0" intLanes=":D_0_0 :D_0_1 :D_2_0 :D_2_1 :D_c0_0" shape="302.00,8.40 302.00,-8.40 298.00,-8.40 298.00,8.40">
        <request index="0" response="10000" foes="10000" cont="0"/>
        <request index="1" response="10000" foes="10000" cont="0"/>
        <request index="2" response="10000" foes="10000" cont="0"/>
        <request index="3" response="10000" foes="10000" cont="0"/>
        <request index="4" response="00000" foes="01111" cont="0"/>
    </junction>
    <junction id="E" type="dead_end" x="400.00" y="0.00" incLanes="D2E_0 D2E_1 D2E_2" intLanes="" shape="400.00,0.00 400.00,-8.40 400.00,0.00"/>
    <junction id="W" type="dead_end" x="0.00" y="0.00" incLanes="C2W_0 C2W_1 C2W_2" intLanes="" shape="0.00,0.00 0.00,8.40 0.00,0.00"/>

    <connection from="C2D" to="D2E" fromLane="1" toLane="1" via=":D_2_0" dir="s" state="m"/>
    <connection from="C2D" to="D2E" fromLane="2" toLane="2" via=":D_2_1" dir="s" state="m"/>
    <connection from="D2C" to="C2W" fromLane="1" toLane="1" via=":C_0_0" dir="s" state="m"/>
    <connection from="D2C" to="C2W" fromLane="2" toLane="2" via=":C_0_1" dir="s" state="m"/>
    <connection from="E2D" to="D2C" fromLane="1" toLane="1" via=":D_0_0" dir="s" state="m"/>
    <connection from="E2D" to="D2C" fromLane="2" toLane="2" via=":D_0_1" dir="s" state="m"/>
    <connection from="W2C" to="C2D" fromLane="1" toLane="1" via=":C_2_0" dir="s" state="m"/>
    <connection from="W2C" to="C2D" fromLane="2" toLane="2" via=":C_2_1" dir="s" state="m"/>

    <connection from=":C_0" to="C2W" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_0" to="C2W" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":C_2" to="C2D" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_2" to="C2D" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":D_0" to="D2C" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":D_0" to="D2C" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":D_2" to="D2E" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":D_2" to="D2E" fromLane="1" toLane="2" dir="s" state="M"/>

    <connection from=":C_c0" to=":C_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_w0" to=":C_c0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_w0" to="C2W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="D2C" to=":C_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_w1" to="C2D" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="W2C" to=":C_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":D_c0" to=":D_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":D_w0" to=":D_c0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":D_w0" to="D2C" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="E2D" to=":D_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":D_w1" to="D2E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C2D" to=":D_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":E_w0" to="E2D" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="D2E" to=":E_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":W_w0" to="W2C" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C2W" to=":W_w0" fromLane="0" toLane="0" dir="s" state="M"/>
</net>
