<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15T19:42:24.049467+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="sumo_nets/rules/shift.nod.xml"/>
        <edge-files value="sumo_nets/rules/shift.edg.xml"/>
    </input>

    <output>
        <output-file value="sumo_nets/rules/shift.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,303.00,3.30" origBoundary="0.00,0.00,303.00,3.30" projParameter="!"/>

    <edge id="W2E" from="W" to="E" priority="-1" shape="0.00,0.00 150.00,0.00 153.00,3.30 303.00,3.30">
        <lane id="W2E_0" index="0" speed="13.89" length="304.46" shape="0.00,-4.80 152.12,-4.80 155.12,-1.50 303.00,-1.50"/>
        <lane id="W2E_1" index="1" speed="13.89" length="304.46" shape="0.00,-1.60 150.71,-1.60 153.71,1.70 303.00,1.70"/>
    </edge>

    <junction id="E" type="dead_end" x="303.00" y="3.30" incLanes="W2E_0 W2E_1" intLanes="" shape="303.00,-3.10 303.00,3.30"/>
    <junction id="W" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,-0.00 0.00,-6.40"/>

</net>
