<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13T06:42:04.927728+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="open_area.nod.xml"/>
        <edge-files value="open_area.edg.xml"/>
    </input>

    <output>
        <output-file value="open_area.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-300.00,-300.00,300.00,-300.00" origBoundary="-300.00,-300.00,300.00,-300.00" projParameter="!"/>

    <edge id="WE" from="west" to="east" priority="-1">
        <lane id="WE_0" index="0" speed="30.00" length="600.00" shape="-300.00,-301.60 300.00,-301.60"/>
    </edge>

    <junction id="east" type="dead_end" x="300.00" y="-300.00" incLanes="WE_0" intLanes="" shape="300.00,-303.20 300.00,-300.00"/>
    <junction id="west" type="dead_end" x="-300.00" y="-300.00" incLanes="" intLanes="" shape="-300.00,-300.00 -300.00,-303.20"/>

</net>
