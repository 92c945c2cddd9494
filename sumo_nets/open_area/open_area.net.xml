<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13T05:44:43.134329+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="sumo_nets/open_area/open_area.nod.xml"/>
        <edge-files value="sumo_nets/open_area/open_area.edg.xml"/>
    </input>

    <output>
        <output-file value="sumo_nets/open_area/open_area.net.xml"/>
    </output>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="200.00,0.00" convBoundary="0.00,0.00,600.00,0.00" origBoundary="-200.00,0.00,400.00,0.00" projParameter="!"/>

    <edge id="WE" from="west" to="east" priority="-1">
        <lane id="WE_0" index="0" speed="30.00" length="600.00" width="100.00" shape="0.00,-50.00 600.00,-50.00"/>
    </edge>

    <junction id="east" type="dead_end" x="600.00" y="0.00" incLanes="WE_0" intLanes="" shape="600.00,-100.00 600.00,0.00"/>
    <junction id="west" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-100.00"/>

</net>
