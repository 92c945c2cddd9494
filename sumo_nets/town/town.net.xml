<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13T06:44:56.846237+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="sumo_nets/town/town.nod.xml"/>
        <edge-files value="sumo_nets/town/town.edg.xml"/>
    </input>

    <output>
        <output-file value="sumo_nets/town/town.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <building_defaults>
        <default.junctions.radius value="8"/>
    </building_defaults>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

    <pedestrian>
        <crossings.guess value="true"/>
    </pedestrian>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" walkingareas="true" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,240.00,240.00" origBoundary="0.00,0.00,240.00,240.00" projParameter="!"/>

    <edge id=":A0_0" function="internal">
        <lane id=":A0_0_0" index="0" disallow="pedestrian" speed="7.10" length="10.97" shape="-1.60,5.20 -1.18,2.22 0.10,0.10 2.22,-1.17 5.20,-1.60"/>
    </edge>
    <edge id=":A0_1" function="internal">
        <lane id=":A0_1_0" index="0" disallow="pedestrian" speed="5.37" length="5.81" shape="5.20,1.60 3.62,1.82 2.50,2.50 1.83,3.62 1.60,5.20"/>
    </edge>
    <edge id=":A0_c0" function="crossing" crossingEdges="A0A1 A1A0">
        <lane id=":A0_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="3.20,3.20 -3.20,3.20" outlineShape="3.20,5.20 -3.20,5.20 -4.64,1.20 -4.91,2.02 -5.20,5.20 -3.20,5.20 -3.20,1.20 3.20,1.20 5.20,3.20 4.59,3.26 4.09,3.42 3.70,3.70 3.42,4.09 3.26,4.59"/>
    </edge>
    <edge id=":A0_w0" function="walkingarea">
        <lane id=":A0_w0_0" index="0" allow="pedestrian" speed="2.78" length="8.91" width="4.00" shape="5.20,-3.20 5.20,-5.20 2.02,-4.91 -0.58,-4.04 -2.60,-2.60 -4.04,-0.58 -4.91,2.02 -5.20,5.20 -3.20,5.20 -2.97,2.63 -2.27,0.53 -1.10,-1.10 0.53,-2.27 2.63,-2.97"/>
    </edge>
    <edge id=":A0_w1" function="walkingarea">
        <lane id=":A0_w1_0" index="0" allow="pedestrian" speed="2.78" length="1.96" width="4.00" shape="3.20,5.20 5.20,5.20 5.20,3.20 4.59,3.26 4.09,3.42 3.70,3.70 3.42,4.09 3.26,4.59"/>
    </edge>
    <edge id=":A1_0" function="internal">
        <lane id=":A1_0_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="-1.60,131.20 -1.60,108.80"/>
    </edge>
    <edge id=":A1_1" function="internal">
        <lane id=":A1_1_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="-1.60,131.20 -0.80,125.60 1.60,121.60 5.60,119.20 11.20,118.40"/>
    </edge>
    <edge id=":A1_2" function="internal">
        <lane id=":A1_2_0" index="0" disallow="pedestrian" speed="8.33" length="11.44" shape="11.20,121.60 7.00,122.20 4.00,124.00 2.20,127.00 2.17,127.20"/>
    </edge>
    <edge id=":A1_3" function="internal">
        <lane id=":A1_3_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="11.20,121.60 5.60,120.80 1.60,118.40 -0.80,114.40 -1.60,108.80"/>
    </edge>
    <edge id=":A1_6" function="internal">
        <lane id=":A1_6_0" index="0" disallow="pedestrian" speed="8.33" length="4.04" shape="2.17,127.20 1.60,131.20"/>
    </edge>
    <edge id=":A1_4" function="internal">
        <lane id=":A1_4_0" index="0" disallow="pedestrian" speed="8.33" length="15.48" shape="1.60,108.80 2.20,113.00 4.00,116.00 7.00,117.80 11.20,118.40"/>
    </edge>
    <edge id=":A1_5" function="internal">
        <lane id=":A1_5_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="1.60,108.80 1.60,131.20"/>
    </edge>
    <edge id=":A1_c0" function="crossing" crossingEdges="A1A2 A2A1">
        <lane id=":A1_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="3.20,129.20 -3.20,129.20" outlineShape="3.20,131.20 -3.20,131.20 -3.20,127.20 3.94,127.20 3.42,128.76"/>
    </edge>
    <edge id=":A1_c1" function="crossing" crossingEdges="A1B1 B1A1">
        <lane id=":A1_c1_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="9.20,116.80 9.20,123.20" outlineShape="11.20,116.70 11.20,123.30 8.76,123.42 7.20,123.94 7.20,116.06 8.76,116.58"/>
    </edge>
    <edge id=":A1_c2" function="crossing" crossingEdges="A1A0 A0A1">
        <lane id=":A1_c2_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="-3.20,110.80 3.20,110.80" outlineShape="-3.20,108.80 3.20,108.80 3.42,111.24 3.94,112.80 -3.20,112.80"/>
    </edge>
    <edge id=":A1_w0" function="walkingarea">
        <lane id=":A1_w0_0" index="0" allow="pedestrian" speed="2.78" length="14.35" width="4.00" shape="-3.20,112.80 -3.20,108.80 -5.20,108.80 -5.20,131.20 -3.20,131.20 -3.20,127.20"/>
    </edge>
    <edge id=":A1_w1" function="walkingarea">
        <lane id=":A1_w1_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="3.20,131.20 5.20,131.20 11.20,125.20 11.20,123.20 8.76,123.42 6.76,124.09 5.20,125.20 4.09,126.76 3.42,128.76"/>
    </edge>
    <edge id=":A1_w2" function="walkingarea">
        <lane id=":A1_w2_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="11.20,116.80 11.20,114.80 5.20,108.80 3.20,108.80 3.42,111.24 4.09,113.24 5.20,114.80 6.76,115.91 8.76,116.58"/>
    </edge>
    <edge id=":A2_0" function="internal">
        <lane id=":A2_0_0" index="0" disallow="pedestrian" speed="7.10" length="10.97" shape="5.20,241.60 2.22,241.18 0.10,239.90 -1.17,237.78 -1.60,234.80"/>
    </edge>
    <edge id=":A2_1" function="internal">
        <lane id=":A2_1_0" index="0" disallow="pedestrian" speed="5.37" length="5.81" shape="1.60,234.80 1.82,236.38 2.50,237.50 3.62,238.17 5.20,238.40"/>
    </edge>
    <edge id=":A2_c0" function="crossing" crossingEdges="A2B2 B2A2">
        <lane id=":A2_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="3.20,236.80 3.20,243.20" outlineShape="5.20,236.70 5.20,243.30 1.20,244.64 2.02,244.91 5.20,245.20 5.20,243.20 1.20,243.20 1.20,236.80 3.20,234.80 3.26,235.41 3.42,235.91 3.70,236.30 4.09,236.58 4.59,236.74"/>
    </edge>
    <edge id=":A2_w0" function="walkingarea">
        <lane id=":A2_w0_0" index="0" allow="pedestrian" speed="2.78" length="8.91" width="4.00" shape="-3.20,234.80 -5.20,234.80 -4.91,237.98 -4.04,240.58 -2.60,242.60 -0.58,244.04 2.02,244.91 5.20,245.20 5.20,243.20 2.63,242.97 0.53,242.27 -1.10,241.10 -2.27,239.47 -2.97,237.37"/>
    </edge>
    <edge id=":A2_w1" function="walkingarea">
        <lane id=":A2_w1_0" index="0" allow="pedestrian" speed="2.78" length="1.96" width="4.00" shape="5.20,236.80 5.20,234.80 3.20,234.80 3.26,235.41 3.42,235.91 3.70,236.30 4.09,236.58 4.59,236.74"/>
    </edge>
    <edge id=":B0_0" function="internal">
        <lane id=":B0_0_0" index="0" disallow="pedestrian" speed="8.33" length="15.48" shape="118.40,11.20 117.80,7.00 116.00,4.00 113.00,2.20 108.80,1.60"/>
    </edge>
    <edge id=":B0_1" function="internal">
        <lane id=":B0_1_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="118.40,11.20 119.20,5.60 121.60,1.60 125.60,-0.80 131.20,-1.60"/>
    </edge>
    <edge id=":B0_2" function="internal">
        <lane id=":B0_2_0" index="0" disallow="pedestrian" speed="8.33" length="11.44" shape="131.20,1.60 127.00,2.20 124.00,4.00 122.20,7.00 122.17,7.20"/>
    </edge>
    <edge id=":B0_3" function="internal">
        <lane id=":B0_3_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="131.20,1.60 108.80,1.60"/>
    </edge>
    <edge id=":B0_6" function="internal">
        <lane id=":B0_6_0" index="0" disallow="pedestrian" speed="8.33" length="4.04" shape="122.17,7.20 121.60,11.20"/>
    </edge>
    <edge id=":B0_4" function="internal">
        <lane id=":B0_4_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="108.80,-1.60 131.20,-1.60"/>
    </edge>
    <edge id=":B0_5" function="internal">
        <lane id=":B0_5_0" index="0" disallow="pedestrian" speed="9.55" length="5.01" shape="108.80,-1.60 113.76,-0.89"/>
    </edge>
    <edge id=":B0_7" function="internal">
        <lane id=":B0_7_0" index="0" disallow="pedestrian" speed="9.55" length="15.63" shape="113.76,-0.89 114.40,-0.80 118.40,1.60 120.80,5.60 121.60,11.20"/>
    </edge>
    <edge id=":B0_c0" function="crossing" crossingEdges="B0B1 B1B0">
        <lane id=":B0_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="123.20,9.20 116.80,9.20" outlineShape="123.30,11.20 116.70,11.20 116.58,8.76 116.06,7.20 123.94,7.20 123.42,8.76"/>
    </edge>
    <edge id=":B0_c1" function="crossing" crossingEdges="B0C0 C0B0">
        <lane id=":B0_c1_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="129.20,-3.20 129.20,3.20" outlineShape="131.20,-3.20 131.20,3.20 128.76,3.42 127.20,3.94 127.20,-3.20"/>
    </edge>
    <edge id=":B0_c2" function="crossing" crossingEdges="B0A0 A0B0">
        <lane id=":B0_c2_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="110.80,3.20 110.80,-3.20" outlineShape="108.80,3.20 108.80,-3.20 112.80,-3.20 112.80,3.94 111.24,3.42"/>
    </edge>
    <edge id=":B0_w0" function="walkingarea">
        <lane id=":B0_w0_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="108.80,3.20 108.80,5.20 114.80,11.20 116.80,11.20 116.58,8.76 115.91,6.76 114.80,5.20 113.24,4.09 111.24,3.42"/>
    </edge>
    <edge id=":B0_w1" function="walkingarea">
        <lane id=":B0_w1_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="123.20,11.20 125.20,11.20 131.20,5.20 131.20,3.20 128.76,3.42 126.76,4.09 125.20,5.20 124.09,6.76 123.42,8.76"/>
    </edge>
    <edge id=":B0_w2" function="walkingarea">
        <lane id=":B0_w2_0" index="0" allow="pedestrian" speed="2.78" length="14.35" width="4.00" shape="127.20,-3.20 131.20,-3.20 131.20,-5.20 108.80,-5.20 108.80,-3.20 112.80,-3.20"/>
    </edge>
    <edge id=":B1_0" function="internal">
        <lane id=":B1_0_0" index="0" disallow="pedestrian" speed="8.33" length="15.48" shape="118.40,131.20 117.80,127.00 116.00,124.00 113.00,122.20 108.80,121.60"/>
    </edge>
    <edge id=":B1_1" function="internal">
        <lane id=":B1_1_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="118.40,131.20 118.40,108.80"/>
    </edge>
    <edge id=":B1_2" function="internal">
        <lane id=":B1_2_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="118.40,131.20 119.20,125.60 121.60,121.60 125.60,119.20 131.20,118.40"/>
    </edge>
    <edge id=":B1_3" function="internal">
        <lane id=":B1_3_0" index="0" disallow="pedestrian" speed="8.33" length="11.44" shape="131.20,121.60 127.00,122.20 124.00,124.00 122.20,127.00 122.17,127.20"/>
    </edge>
    <edge id=":B1_4" function="internal">
        <lane id=":B1_4_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="131.20,121.60 108.80,121.60"/>
    </edge>
    <edge id=":B1_5" function="internal">
        <lane id=":B1_5_0" index="0" disallow="pedestrian" speed="9.55" length="5.01" shape="131.20,121.60 126.24,120.89"/>
    </edge>
    <edge id=":B1_12" function="internal">
        <lane id=":B1_12_0" index="0" disallow="pedestrian" speed="8.33" length="4.04" shape="122.17,127.20 121.60,131.20"/>
    </edge>
    <edge id=":B1_13" function="internal">
        <lane id=":B1_13_0" index="0" disallow="pedestrian" speed="9.55" length="15.63" shape="126.24,120.89 125.60,120.80 121.60,118.40 119.20,114.40 118.40,108.80"/>
    </edge>
    <edge id=":B1_6" function="internal">
        <lane id=":B1_6_0" index="0" disallow="pedestrian" speed="8.33" length="15.48" shape="121.60,108.80 122.20,113.00 124.00,116.00 127.00,117.80 131.20,118.40"/>
    </edge>
    <edge id=":B1_7" function="internal">
        <lane id=":B1_7_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="121.60,108.80 121.60,131.20"/>
    </edge>
    <edge id=":B1_8" function="internal">
        <lane id=":B1_8_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="121.60,108.80 120.80,114.40 118.40,118.40 114.40,120.80 108.80,121.60"/>
    </edge>
    <edge id=":B1_9" function="internal">
        <lane id=":B1_9_0" index="0" disallow="pedestrian" speed="8.33" length="11.44" shape="108.80,118.40 113.00,117.80 116.00,116.00 117.80,113.00 117.83,112.80"/>
    </edge>
    <edge id=":B1_10" function="internal">
        <lane id=":B1_10_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="108.80,118.40 131.20,118.40"/>
    </edge>
    <edge id=":B1_11" function="internal">
        <lane id=":B1_11_0" index="0" disallow="pedestrian" speed="9.55" length="5.01" shape="108.80,118.40 113.76,119.11"/>
    </edge>
    <edge id=":B1_14" function="internal">
        <lane id=":B1_14_0" index="0" disallow="pedestrian" speed="8.33" length="4.04" shape="117.83,112.80 118.40,108.80"/>
    </edge>
    <edge id=":B1_15" function="internal">
        <lane id=":B1_15_0" index="0" disallow="pedestrian" speed="9.55" length="15.63" shape="113.76,119.11 114.40,119.20 118.40,121.60 120.80,125.60 121.60,131.20"/>
    </edge>
    <edge id=":B1_c0" function="crossing" crossingEdges="B1B2 B2B1">
        <lane id=":B1_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="123.20,129.20 116.80,129.20" outlineShape="123.30,131.20 116.70,131.20 116.58,128.76 116.06,127.20 123.94,127.20 123.42,128.76"/>
    </edge>
    <edge id=":B1_c1" function="crossing" crossingEdges="B1C1 C1B1">
        <lane id=":B1_c1_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="129.20,116.80 129.20,123.20" outlineShape="131.20,116.70 131.20,123.30 128.76,123.42 127.20,123.94 127.20,116.06 128.76,116.58"/>
    </edge>
    <edge id=":B1_c2" function="crossing" crossingEdges="B1B0 B0B1">
        <lane id=":B1_c2_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="116.80,110.80 123.20,110.80" outlineShape="116.70,108.80 123.30,108.80 123.42,111.24 123.94,112.80 116.06,112.80 116.58,111.24"/>
    </edge>
    <edge id=":B1_c3" function="crossing" crossingEdges="B1A1 A1B1">
        <lane id=":B1_c3_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="110.80,123.20 110.80,116.80" outlineShape="108.80,123.30 108.80,116.70 111.24,116.58 112.80,116.06 112.80,123.94 111.24,123.42"/>
    </edge>
    <edge id=":B1_w0" function="walkingarea">
        <lane id=":B1_w0_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="108.80,123.20 108.80,125.20 114.80,131.20 116.80,131.20 116.58,128.76 115.91,126.76 114.80,125.20 113.24,124.09 111.24,123.42"/>
    </edge>
    <edge id=":B1_w1" function="walkingarea">
        <lane id=":B1_w1_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="123.20,131.20 125.20,131.20 131.20,125.20 131.20,123.20 128.76,123.42 126.76,124.09 125.20,125.20 124.09,126.76 123.42,128.76"/>
    </edge>
    <edge id=":B1_w2" function="walkingarea">
        <lane id=":B1_w2_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="131.20,116.80 131.20,114.80 125.20,108.80 123.20,108.80 123.42,111.24 124.09,113.24 125.20,114.80 126.76,115.91 128.76,116.58"/>
    </edge>
    <edge id=":B1_w3" function="walkingarea">
        <lane id=":B1_w3_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="116.80,108.80 114.80,108.80 108.80,114.80 108.80,116.80 111.24,116.58 113.24,115.91 114.80,114.80 115.91,113.24 116.58,111.24"/>
    </edge>
    <edge id=":B2_0" function="internal">
        <lane id=":B2_0_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="131.20,241.60 108.80,241.60"/>
    </edge>
    <edge id=":B2_1" function="internal">
        <lane id=":B2_1_0" index="0" disallow="pedestrian" speed="9.55" length="5.01" shape="131.20,241.60 126.24,240.89"/>
    </edge>
    <edge id=":B2_6" function="internal">
        <lane id=":B2_6_0" index="0" disallow="pedestrian" speed="9.55" length="15.63" shape="126.24,240.89 125.60,240.80 121.60,238.40 119.20,234.40 118.40,228.80"/>
    </edge>
    <edge id=":B2_2" function="internal">
        <lane id=":B2_2_0" index="0" disallow="pedestrian" speed="8.33" length="15.48" shape="121.60,228.80 122.20,233.00 124.00,236.00 127.00,237.80 131.20,238.40"/>
    </edge>
    <edge id=":B2_3" function="internal">
        <lane id=":B2_3_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="121.60,228.80 120.80,234.40 118.40,238.40 114.40,240.80 108.80,241.60"/>
    </edge>
    <edge id=":B2_4" function="internal">
        <lane id=":B2_4_0" index="0" disallow="pedestrian" speed="8.33" length="11.44" shape="108.80,238.40 113.00,237.80 116.00,236.00 117.80,233.00 117.83,232.80"/>
    </edge>
    <edge id=":B2_5" function="internal">
        <lane id=":B2_5_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="108.80,238.40 131.20,238.40"/>
    </edge>
    <edge id=":B2_7" function="internal">
        <lane id=":B2_7_0" index="0" disallow="pedestrian" speed="8.33" length="4.04" shape="117.83,232.80 118.40,228.80"/>
    </edge>
    <edge id=":B2_c0" function="crossing" crossingEdges="B2C2 C2B2">
        <lane id=":B2_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="129.20,236.80 129.20,243.20" outlineShape="131.20,236.70 131.20,243.30 127.20,243.20 127.20,236.06 128.76,236.58"/>
    </edge>
    <edge id=":B2_c1" function="crossing" crossingEdges="B2B1 B1B2">
        <lane id=":B2_c1_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="116.80,230.80 123.20,230.80" outlineShape="116.70,228.80 123.30,228.80 123.42,231.24 123.94,232.80 116.06,232.80 116.58,231.24"/>
    </edge>
    <edge id=":B2_c2" function="crossing" crossingEdges="B2A2 A2B2">
        <lane id=":B2_c2_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="110.80,243.20 110.80,236.80" outlineShape="108.80,243.30 108.80,236.70 111.24,236.58 112.80,236.06 112.80,243.20"/>
    </edge>
    <edge id=":B2_w0" function="walkingarea">
        <lane id=":B2_w0_0" index="0" allow="pedestrian" speed="2.78" length="14.35" width="4.00" shape="112.80,243.20 108.80,243.20 108.80,245.20 131.20,245.20 131.20,243.20 127.20,243.20"/>
    </edge>
    <edge id=":B2_w1" function="walkingarea">
        <lane id=":B2_w1_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="131.20,236.80 131.20,234.80 125.20,228.80 123.20,228.80 123.42,231.24 124.09,233.24 125.20,234.80 126.76,235.91 128.76,236.58"/>
    </edge>
    <edge id=":B2_w2" function="walkingarea">
        <lane id=":B2_w2_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="116.80,228.80 114.80,228.80 108.80,234.80 108.80,236.80 111.24,236.58 113.24,235.91 114.80,234.80 115.91,233.24 116.58,231.24"/>
    </edge>
    <edge id=":C0_0" function="internal">
        <lane id=":C0_0_0" index="0" disallow="pedestrian" speed="5.37" length="5.81" shape="238.40,5.20 238.18,3.62 237.50,2.50 236.38,1.83 234.80,1.60"/>
    </edge>
    <edge id=":C0_1" function="internal">
        <lane id=":C0_1_0" index="0" disallow="pedestrian" speed="7.10" length="10.97" shape="234.80,-1.60 237.78,-1.18 239.90,0.10 241.18,2.22 241.60,5.20"/>
    </edge>
    <edge id=":C0_c0" function="crossing" crossingEdges="C0C1 C1C0">
        <lane id=":C0_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="243.20,3.20 236.80,3.20" outlineShape="243.30,5.20 236.70,5.20 234.80,3.20 234.80,5.20 236.80,5.20 236.80,1.20 243.20,1.20 244.64,1.20 244.04,-0.58 242.60,-2.60 240.58,-4.04 237.98,-4.91 234.80,-5.20 234.80,-3.20 237.37,-2.97 239.47,-2.27 241.10,-1.10 242.27,0.53 242.97,2.63"/>
    </edge>
    <edge id=":C0_w0" function="walkingarea">
        <lane id=":C0_w0_0" index="0" allow="pedestrian" speed="2.78" length="1.96" width="4.00" shape="234.80,3.20 234.80,5.20 236.80,5.20 236.74,4.59 236.58,4.09 236.30,3.70 235.91,3.42 235.41,3.26"/>
    </edge>
    <edge id=":C0_w1" function="walkingarea">
        <lane id=":C0_w1_0" index="0" allow="pedestrian" speed="2.78" length="8.91" width="4.00" shape="243.20,5.20 245.20,5.20 244.91,2.02 244.04,-0.58 242.60,-2.60 240.58,-4.04 237.98,-4.91 234.80,-5.20 234.80,-3.20 237.37,-2.97 239.47,-2.27 241.10,-1.10 242.27,0.53 242.97,2.63"/>
    </edge>
    <edge id=":C1_0" function="internal">
        <lane id=":C1_0_0" index="0" disallow="pedestrian" speed="8.33" length="15.48" shape="238.40,131.20 237.80,127.00 236.00,124.00 233.00,122.20 228.80,121.60"/>
    </edge>
    <edge id=":C1_1" function="internal">
        <lane id=":C1_1_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="238.40,131.20 238.40,108.80"/>
    </edge>
    <edge id=":C1_2" function="internal">
        <lane id=":C1_2_0" index="0" disallow="pedestrian" speed="13.89" length="22.40" shape="241.60,108.80 241.60,131.20"/>
    </edge>
    <edge id=":C1_3" function="internal">
        <lane id=":C1_3_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="241.60,108.80 240.80,114.40 238.40,118.40 234.40,120.80 228.80,121.60"/>
    </edge>
    <edge id=":C1_4" function="internal">
        <lane id=":C1_4_0" index="0" disallow="pedestrian" speed="8.33" length="11.44" shape="228.80,118.40 233.00,117.80 236.00,116.00 237.80,113.00 237.83,112.80"/>
    </edge>
    <edge id=":C1_5" function="internal">
        <lane id=":C1_5_0" index="0" disallow="pedestrian" speed="9.55" length="20.64" shape="228.80,118.40 234.40,119.20 238.40,121.60 240.80,125.60 241.60,131.20"/>
    </edge>
    <edge id=":C1_6" function="internal">
        <lane id=":C1_6_0" index="0" disallow="pedestrian" speed="8.33" length="4.04" shape="237.83,112.80 238.40,108.80"/>
    </edge>
    <edge id=":C1_c0" function="crossing" crossingEdges="C1C2 C2C1">
        <lane id=":C1_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="243.20,129.20 236.80,129.20" outlineShape="243.30,131.20 236.70,131.20 236.58,128.76 236.06,127.20 243.20,127.20"/>
    </edge>
    <edge id=":C1_c1" function="crossing" crossingEdges="C1C0 C0C1">
        <lane id=":C1_c1_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="236.80,110.80 243.20,110.80" outlineShape="236.70,108.80 243.30,108.80 243.20,112.80 236.06,112.80 236.58,111.24"/>
    </edge>
    <edge id=":C1_c2" function="crossing" crossingEdges="C1B1 B1C1">
        <lane id=":C1_c2_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="230.80,123.20 230.80,116.80" outlineShape="228.80,123.30 228.80,116.70 231.24,116.58 232.80,116.06 232.80,123.94 231.24,123.42"/>
    </edge>
    <edge id=":C1_w0" function="walkingarea">
        <lane id=":C1_w0_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="228.80,123.20 228.80,125.20 234.80,131.20 236.80,131.20 236.58,128.76 235.91,126.76 234.80,125.20 233.24,124.09 231.24,123.42"/>
    </edge>
    <edge id=":C1_w1" function="walkingarea">
        <lane id=":C1_w1_0" index="0" allow="pedestrian" speed="2.78" length="14.35" width="4.00" shape="243.20,127.20 243.20,131.20 245.20,131.20 245.20,108.80 243.20,108.80 243.20,112.80"/>
    </edge>
    <edge id=":C1_w2" function="walkingarea">
        <lane id=":C1_w2_0" index="0" allow="pedestrian" speed="2.78" length="6.95" width="4.00" shape="236.80,108.80 234.80,108.80 228.80,114.80 228.80,116.80 231.24,116.58 233.24,115.91 234.80,114.80 235.91,113.24 236.58,111.24"/>
    </edge>
    <edge id=":C2_0" function="internal">
        <lane id=":C2_0_0" index="0" disallow="pedestrian" speed="7.10" length="10.97" shape="241.60,234.80 241.18,237.78 239.90,239.90 237.78,241.18 234.80,241.60"/>
    </edge>
    <edge id=":C2_1" function="internal">
        <lane id=":C2_1_0" index="0" disallow="pedestrian" speed="5.37" length="5.81" shape="234.80,238.40 236.38,238.18 237.50,237.50 238.17,236.38 238.40,234.80"/>
    </edge>
    <edge id=":C2_c0" function="crossing" crossingEdges="C2C1 C1C2">
        <lane id=":C2_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.40" width="4.00" shape="236.80,236.80 243.20,236.80" outlineShape="236.70,234.80 243.30,234.80 244.64,238.80 244.91,237.98 245.20,234.80 243.20,234.80 243.20,238.80 236.80,238.80 234.80,236.80 235.41,236.74 235.91,236.58 236.30,236.30 236.58,235.91 236.74,235.41"/>
    </edge>
    <edge id=":C2_w0" function="walkingarea">
        <lane id=":C2_w0_0" index="0" allow="pedestrian" speed="2.78" length="8.91" width="4.00" shape="234.80,243.20 234.80,245.20 237.98,244.91 240.58,244.04 242.60,242.60 244.04,240.58 244.91,237.98 245.20,234.80 243.20,234.80 242.97,237.37 242.27,239.47 241.10,241.10 239.47,242.27 237.37,242.97"/>
    </edge>
    <edge id=":C2_w1" function="walkingarea">
        <lane id=":C2_w1_0" index="0" allow="pedestrian" speed="2.78" length="1.96" width="4.00" shape="236.80,234.80 234.80,234.80 234.80,236.80 235.41,236.74 235.91,236.58 236.30,236.30 236.58,235.91 236.74,235.41"/>
    </edge>

    <edge id="A0A1" from="A0" to="A1" priority="2">
        <lane id="A0A1_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="4.20,5.20 4.20,108.80"/>
        <lane id="A0A1_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="1.60,5.20 1.60,108.80"/>
    </edge>
    <edge id="A0B0" from="A0" to="B0" priority="3">
        <lane id="A0B0_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="5.20,-4.20 108.80,-4.20"/>
        <lane id="A0B0_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="5.20,-1.60 108.80,-1.60"/>
    </edge>
    <edge id="A1A0" from="A1" to="A0" priority="2">
        <lane id="A1A0_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="-4.20,108.80 -4.20,5.20"/>
        <lane id="A1A0_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="-1.60,108.80 -1.60,5.20"/>
    </edge>
    <edge id="A1A2" from="A1" to="A2" priority="2">
        <lane id="A1A2_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="4.20,131.20 4.20,234.80"/>
        <lane id="A1A2_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="1.60,131.20 1.60,234.80"/>
    </edge>
    <edge id="A1B1" from="A1" to="B1" priority="3">
        <lane id="A1B1_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="11.20,115.80 108.80,115.80"/>
        <lane id="A1B1_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="11.20,118.40 108.80,118.40"/>
    </edge>
    <edge id="A2A1" from="A2" to="A1" priority="2">
        <lane id="A2A1_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="-4.20,234.80 -4.20,131.20"/>
        <lane id="A2A1_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="-1.60,234.80 -1.60,131.20"/>
    </edge>
    <edge id="A2B2" from="A2" to="B2" priority="3">
        <lane id="A2B2_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="5.20,235.80 108.80,235.80"/>
        <lane id="A2B2_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="5.20,238.40 108.80,238.40"/>
    </edge>
    <edge id="B0A0" from="B0" to="A0" priority="3">
        <lane id="B0A0_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="108.80,4.20 5.20,4.20"/>
        <lane id="B0A0_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="108.80,1.60 5.20,1.60"/>
    </edge>
    <edge id="B0B1" from="B0" to="B1" priority="2">
        <lane id="B0B1_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="124.20,11.20 124.20,108.80"/>
        <lane id="B0B1_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="121.60,11.20 121.60,108.80"/>
    </edge>
    <edge id="B0C0" from="B0" to="C0" priority="3">
        <lane id="B0C0_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="131.20,-4.20 234.80,-4.20"/>
        <lane id="B0C0_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="131.20,-1.60 234.80,-1.60"/>
    </edge>
    <edge id="B1A1" from="B1" to="A1" priority="3">
        <lane id="B1A1_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="108.80,124.20 11.20,124.20"/>
        <lane id="B1A1_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="108.80,121.60 11.20,121.60"/>
    </edge>
    <edge id="B1B0" from="B1" to="B0" priority="2">
        <lane id="B1B0_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="115.80,108.80 115.80,11.20"/>
        <lane id="B1B0_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="118.40,108.80 118.40,11.20"/>
    </edge>
    <edge id="B1B2" from="B1" to="B2" priority="2">
        <lane id="B1B2_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="124.20,131.20 124.20,228.80"/>
        <lane id="B1B2_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="121.60,131.20 121.60,228.80"/>
    </edge>
    <edge id="B1C1" from="B1" to="C1" priority="3">
        <lane id="B1C1_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="131.20,115.80 228.80,115.80"/>
        <lane id="B1C1_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="131.20,118.40 228.80,118.40"/>
    </edge>
    <edge id="B2A2" from="B2" to="A2" priority="3">
        <lane id="B2A2_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="108.80,244.20 5.20,244.20"/>
        <lane id="B2A2_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="108.80,241.60 5.20,241.60"/>
    </edge>
    <edge id="B2B1" from="B2" to="B1" priority="2">
        <lane id="B2B1_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="115.80,228.80 115.80,131.20"/>
        <lane id="B2B1_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="118.40,228.80 118.40,131.20"/>
    </edge>
    <edge id="B2C2" from="B2" to="C2" priority="3">
        <lane id="B2C2_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="131.20,235.80 234.80,235.80"/>
        <lane id="B2C2_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="131.20,238.40 234.80,238.40"/>
    </edge>
    <edge id="C0B0" from="C0" to="B0" priority="3">
        <lane id="C0B0_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="234.80,4.20 131.20,4.20"/>
        <lane id="C0B0_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="234.80,1.60 131.20,1.60"/>
    </edge>
    <edge id="C0C1" from="C0" to="C1" priority="2">
        <lane id="C0C1_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="244.20,5.20 244.20,108.80"/>
        <lane id="C0C1_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="241.60,5.20 241.60,108.80"/>
    </edge>
    <edge id="C1B1" from="C1" to="B1" priority="3">
        <lane id="C1B1_0" index="0" allow="pedestrian" speed="13.89" length="97.60" width="2.00" shape="228.80,124.20 131.20,124.20"/>
        <lane id="C1B1_1" index="1" disallow="pedestrian" speed="13.89" length="97.60" shape="228.80,121.60 131.20,121.60"/>
    </edge>
    <edge id="C1C0" from="C1" to="C0" priority="2">
        <lane id="C1C0_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="235.80,108.80 235.80,5.20"/>
        <lane id="C1C0_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="238.40,108.80 238.40,5.20"/>
    </edge>
    <edge id="C1C2" from="C1" to="C2" priority="2">
        <lane id="C1C2_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="244.20,131.20 244.20,234.80"/>
        <lane id="C1C2_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="241.60,131.20 241.60,234.80"/>
    </edge>
    <edge id="C2B2" from="C2" to="B2" priority="3">
        <lane id="C2B2_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="234.80,244.20 131.20,244.20"/>
        <lane id="C2B2_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="234.80,241.60 131.20,241.60"/>
    </edge>
    <edge id="C2C1" from="C2" to="C1" priority="2">
        <lane id="C2C1_0" index="0" allow="pedestrian" speed="13.89" length="103.60" width="2.00" shape="235.80,234.80 235.80,131.20"/>
        <lane id="C2C1_1" index="1" disallow="pedestrian" speed="13.89" length="103.60" shape="238.40,234.80 238.40,131.20"/>
    </edge>

    <junction id="A0" type="priority" x="0.00" y="0.00" incLanes="A1A0_0 A1A0_1 B0A0_0 B0A0_1 :A0_w1_0" intLanes=":A0_0_0 :A0_1_0 :A0_c0_0" shape="-5.20,5.20 5.20,5.20 5.20,-5.20 2.02,-4.91 -0.58,-4.04 -2.60,-2.60 -4.04,-0.58 -4.91,2.02" radius="6.00">
        <request index="0" response="000" foes="100" cont="0"/>
        <request index="1" response="100" foes="100" cont="0"/>
        <request index="2" response="001" foes="011" cont="0"/>
    </junction>
    <junction id="A1" type="priority" x="0.00" y="120.00" incLanes="A2A1_0 A2A1_1 B1A1_0 B1A1_1 A0A1_0 A0A1_1 :A1_w1_0 :A1_w2_0 :A1_w0_0" intLanes=":A1_0_0 :A1_1_0 :A1_6_0 :A1_3_0 :A1_4_0 :A1_5_0 :A1_c0_0 :A1_c1_0 :A1_c2_0" shape="-5.20,131.20 5.20,131.20 5.87,127.87 6.70,126.70 7.87,125.87 9.37,125.37 11.20,125.20 11.20,114.80 7.87,114.13 6.70,113.30 5.87,112.13 5.37,110.63 5.20,108.80 -5.20,108.80" radius="6.00">
        <request index="0" response="000001000" foes="101001000" cont="0"/>
        <request index="1" response="010111000" foes="011111000" cont="0"/>
        <request index="2" response="001000000" foes="011100000" cont="1"/>
        <request index="3" response="100000000" foes="110100011" cont="0"/>
        <request index="4" response="010000000" foes="110000010" cont="0"/>
        <request index="5" response="000001100" foes="101001110" cont="0"/>
        <request index="6" response="000100011" foes="000100111" cont="0"/>
        <request index="7" response="000001100" foes="000011110" cont="0"/>
        <request index="8" response="000110001" foes="000111001" cont="0"/>
    </junction>
    <junction id="A2" type="priority" x="0.00" y="240.00" incLanes="B2A2_0 B2A2_1 A1A2_0 A1A2_1 :A2_w1_0" intLanes=":A2_0_0 :A2_1_0 :A2_c0_0" shape="5.20,245.20 5.20,234.80 -5.20,234.80 -4.91,237.98 -4.04,240.58 -2.60,242.60 -0.58,244.04 2.02,244.91" radius="6.00">
        <request index="0" response="000" foes="100" cont="0"/>
        <request index="1" response="100" foes="100" cont="0"/>
        <request index="2" response="001" foes="011" cont="0"/>
    </junction>
    <junction id="B0" type="priority" x="120.00" y="0.00" incLanes="B1B0_0 B1B0_1 C0B0_0 C0B0_1 A0B0_0 A0B0_1 :B0_w1_0 :B0_w2_0 :B0_w0_0" intLanes=":B0_0_0 :B0_1_0 :B0_6_0 :B0_3_0 :B0_4_0 :B0_7_0 :B0_c0_0 :B0_c1_0 :B0_c2_0" shape="114.80,11.20 125.20,11.20 125.87,7.87 126.70,6.70 127.87,5.87 129.37,5.37 131.20,5.20 131.20,-5.20 108.80,-5.20 108.80,5.20 112.13,5.87 113.30,6.70 114.13,7.87 114.63,9.37" radius="6.00">
        <request index="0" response="100001000" foes="101001000" cont="0"/>
        <request index="1" response="010111000" foes="011111000" cont="0"/>
        <request index="2" response="001000000" foes="011100000" cont="1"/>
        <request index="3" response="000000000" foes="110100011" cont="0"/>
        <request index="4" response="000000000" foes="110000010" cont="0"/>
        <request index="5" response="001001100" foes="101001110" cont="1"/>
        <request index="6" response="000000011" foes="000100111" cont="0"/>
        <request index="7" response="000011100" foes="000011110" cont="0"/>
        <request index="8" response="000111000" foes="000111001" cont="0"/>
    </junction>
    <junction id="B1" type="priority" x="120.00" y="120.00" incLanes="B2B1_0 B2B1_1 C1B1_0 C1B1_1 B0B1_0 B0B1_1 A1B1_0 A1B1_1 :B1_w1_0 :B1_w2_0 :B1_w3_0 :B1_w0_0" intLanes=":B1_0_0 :B1_1_0 :B1_2_0 :B1_12_0 :B1_4_0 :B1_13_0 :B1_6_0 :B1_7_0 :B1_8_0 :B1_14_0 :B1_10_0 :B1_15_0 :B1_c0_0 :B1_c1_0 :B1_c2_0 :B1_c3_0" shape="114.80,131.20 125.20,131.20 125.87,127.87 126.70,126.70 127.87,125.87 129.37,125.37 131.20,125.20 131.20,114.80 127.87,114.13 126.70,113.30 125.87,112.13 125.37,110.63 125.20,108.80 114.80,108.80 114.13,112.13 113.30,113.30 112.13,114.13 110.63,114.63 108.80,114.80 108.80,125.20 112.13,125.87 113.30,126.70 114.13,127.87 114.63,129.37" radius="6.00">
        <request index="0"  response="1000000000010000" foes="1001000100010000" cont="0"/>
        <request index="1"  response="0000111000110000" foes="0101111100110000" cont="0"/>
        <request index="2"  response="0010110011110000" foes="0011110011110000" cont="0"/>
        <request index="3"  response="0001000000000000" foes="0011100010000000" cont="1"/>
        <request index="4"  response="0000000000000000" foes="1010100110000111" cont="0"/>
        <request index="5"  response="0100011000000000" foes="0110011110000110" cont="1"/>
        <request index="6"  response="0010010000000000" foes="0110010000000100" cont="0"/>
        <request index="7"  response="0000110000111000" foes="0101110000111100" cont="0"/>
        <request index="8"  response="1000110000110011" foes="1100110000110011" cont="0"/>
        <request index="9"  response="0100000000000000" foes="1100000000100010" cont="1"/>
        <request index="10" response="0000000000000000" foes="1010000111100110" cont="0"/>
        <request index="11" response="0001000000011000" foes="1001000110011110" cont="1"/>
        <request index="12" response="0000000010000111" foes="0000100010001111" cont="0"/>
        <request index="13" response="0000010000111000" foes="0000010001111100" cont="0"/>
        <request index="14" response="0000000111000010" foes="0000001111100010" cont="0"/>
        <request index="15" response="0000111000010000" foes="0000111100010001" cont="0"/>
    </junction>
    <junction id="B2" type="priority" x="120.00" y="240.00" incLanes="C2B2_0 C2B2_1 B1B2_0 B1B2_1 A2B2_0 A2B2_1 :B2_w1_0 :B2_w2_0 :B2_w0_0" intLanes=":B2_0_0 :B2_6_0 :B2_2_0 :B2_3_0 :B2_7_0 :B2_5_0 :B2_c0_0 :B2_c1_0 :B2_c2_0" shape="131.20,245.20 131.20,234.80 127.87,234.13 126.70,233.30 125.87,232.13 125.37,230.63 125.20,228.80 114.80,228.80 114.13,232.13 113.30,233.30 112.13,234.13 110.63,234.63 108.80,234.80 108.80,245.20" radius="6.00">
        <request index="0" response="000000000" foes="101001000" cont="0"/>
        <request index="1" response="010110000" foes="011111000" cont="1"/>
        <request index="2" response="001100000" foes="011100000" cont="0"/>
        <request index="3" response="100100011" foes="110100011" cont="0"/>
        <request index="4" response="010000000" foes="110000010" cont="1"/>
        <request index="5" response="000000000" foes="101001110" cont="0"/>
        <request index="6" response="000100011" foes="000100111" cont="0"/>
        <request index="7" response="000001100" foes="000011110" cont="0"/>
        <request index="8" response="000110001" foes="000111001" cont="0"/>
    </junction>
    <junction id="C0" type="priority" x="240.00" y="0.00" incLanes="C1C0_0 C1C0_1 B0C0_0 B0C0_1 :C0_w1_0" intLanes=":C0_0_0 :C0_1_0 :C0_c0_0" shape="234.80,5.20 245.20,5.20 244.91,2.02 244.04,-0.58 242.60,-2.60 240.58,-4.04 237.98,-4.91 234.80,-5.20" radius="6.00">
        <request index="0" response="000" foes="100" cont="0"/>
        <request index="1" response="100" foes="100" cont="0"/>
        <request index="2" response="001" foes="011" cont="0"/>
    </junction>
    <junction id="C1" type="priority" x="240.00" y="120.00" incLanes="C2C1_0 C2C1_1 C0C1_0 C0C1_1 B1C1_0 B1C1_1 :C1_w1_0 :C1_w2_0 :C1_w0_0" intLanes=":C1_0_0 :C1_1_0 :C1_2_0 :C1_3_0 :C1_6_0 :C1_5_0 :C1_c0_0 :C1_c1_0 :C1_c2_0" shape="234.80,131.20 245.20,131.20 245.20,108.80 234.80,108.80 234.13,112.13 233.30,113.30 232.13,114.13 230.63,114.63 228.80,114.80 228.80,125.20 232.13,125.87 233.30,126.70 234.13,127.87 234.63,129.37" radius="6.00">
        <request index="0" response="100000000" foes="101001000" cont="0"/>
        <request index="1" response="000110000" foes="011111000" cont="0"/>
        <request index="2" response="000100000" foes="011100000" cont="0"/>
        <request index="3" response="100100011" foes="110100011" cont="0"/>
        <request index="4" response="010000000" foes="110000010" cont="1"/>
        <request index="5" response="001000000" foes="101001110" cont="0"/>
        <request index="6" response="000000111" foes="000100111" cont="0"/>
        <request index="7" response="000001110" foes="000011110" cont="0"/>
        <request index="8" response="000110000" foes="000111001" cont="0"/>
    </junction>
    <junction id="C2" type="priority" x="240.00" y="240.00" incLanes="C1C2_0 C1C2_1 B2C2_0 B2C2_1 :C2_w1_0" intLanes=":C2_0_0 :C2_1_0 :C2_c0_0" shape="245.20,234.80 234.80,234.80 234.80,245.20 237.98,244.91 240.58,244.04 242.60,242.60 244.04,240.58 244.91,237.98" radius="6.00">
        <request index="0" response="000" foes="100" cont="0"/>
        <request index="1" response="100" foes="100" cont="0"/>
        <request index="2" response="001" foes="011" cont="0"/>
    </junction>

    <junction id=":A1_6_0" type="internal" x="2.17" y="127.20" incLanes=":A1_2_0" intLanes=":A1_5_0 :A1_c0_0 :A1_c1_0"/>
    <junction id=":B0_6_0" type="internal" x="122.17" y="7.20" incLanes=":B0_2_0" intLanes=":B0_5_0 :B0_c0_0 :B0_c1_0"/>
    <junction id=":B0_7_0" type="internal" x="113.76" y="-0.89" incLanes=":B0_5_0 C0B0_1" intLanes=":B0_1_0 :B0_2_0 :B0_3_0 :B0_c0_0 :B0_c2_0"/>
    <junction id=":B1_12_0" type="internal" x="122.17" y="127.20" incLanes=":B1_3_0" intLanes=":B1_7_0 :B1_11_0 :B1_c0_0 :B1_c1_0"/>
    <junction id=":B1_13_0" type="internal" x="126.24" y="120.89" incLanes=":B1_5_0 A1B1_1" intLanes=":B1_1_0 :B1_2_0 :B1_7_0 :B1_8_0 :B1_9_0 :B1_10_0 :B1_c1_0 :B1_c2_0"/>
    <junction id=":B1_14_0" type="internal" x="117.83" y="112.80" incLanes=":B1_9_0" intLanes=":B1_1_0 :B1_5_0 :B1_c2_0 :B1_c3_0"/>
    <junction id=":B1_15_0" type="internal" x="113.76" y="119.11" incLanes=":B1_11_0 C1B1_1" intLanes=":B1_1_0 :B1_2_0 :B1_3_0 :B1_4_0 :B1_7_0 :B1_8_0 :B1_c0_0 :B1_c3_0"/>
    <junction id=":B2_6_0" type="internal" x="126.24" y="240.89" incLanes=":B2_1_0 A2B2_1" intLanes=":B2_3_0 :B2_4_0 :B2_5_0 :B2_c0_0 :B2_c1_0"/>
    <junction id=":B2_7_0" type="internal" x="117.83" y="232.80" incLanes=":B2_4_0" intLanes=":B2_1_0 :B2_c1_0 :B2_c2_0"/>
    <junction id=":C1_6_0" type="internal" x="237.83" y="112.80" incLanes=":C1_4_0" intLanes=":C1_1_0 :C1_c1_0 :C1_c2_0"/>

    <connection from="A0A1" to="A1B1" fromLane="1" toLane="1" via=":A1_4_0" dir="r" state="m"/>
    <connection from="A0A1" to="A1A2" fromLane="1" toLane="1" via=":A1_5_0" dir="s" state="m"/>
    <connection from="A0B0" to="B0C0" fromLane="1" toLane="1" via=":B0_4_0" dir="s" state="M"/>
    <connection from="A0B0" to="B0B1" fromLane="1" toLane="1" via=":B0_5_0" dir="l" state="m"/>
    <connection from="A1A0" to="A0B0" fromLane="1" toLane="1" via=":A0_0_0" dir="l" state="M"/>
    <connection from="A1A2" to="A2B2" fromLane="1" toLane="1" via=":A2_1_0" dir="r" state="m"/>
    <connection from="A1B1" to="B1B0" fromLane="1" toLane="1" via=":B1_9_0" dir="r" state="m"/>
    <connection from="A1B1" to="B1C1" fromLane="1" toLane="1" via=":B1_10_0" dir="s" state="M"/>
    <connection from="A1B1" to="B1B2" fromLane="1" toLane="1" via=":B1_11_0" dir="l" state="m"/>
    <connection from="A2A1" to="A1A0" fromLane="1" toLane="1" via=":A1_0_0" dir="s" state="m"/>
    <connection from="A2A1" to="A1B1" fromLane="1" toLane="1" via=":A1_1_0" dir="l" state="m"/>
    <connection from="A2B2" to="B2B1" fromLane="1" toLane="1" via=":B2_4_0" dir="r" state="m"/>
    <connection from="A2B2" to="B2C2" fromLane="1" toLane="1" via=":B2_5_0" dir="s" state="M"/>
    <connection from="B0A0" to="A0A1" fromLane="1" toLane="1" via=":A0_1_0" dir="r" state="m"/>
    <connection from="B0B1" to="B1C1" fromLane="1" toLane="1" via=":B1_6_0" dir="r" state="m"/>
    <connection from="B0B1" to="B1B2" fromLane="1" toLane="1" via=":B1_7_0" dir="s" state="m"/>
    <connection from="B0B1" to="B1A1" fromLane="1" toLane="1" via=":B1_8_0" dir="l" state="m"/>
    <connection from="B0C0" to="C0C1" fromLane="1" toLane="1" via=":C0_1_0" dir="l" state="m"/>
    <connection from="B1A1" to="A1A2" fromLane="1" toLane="1" via=":A1_2_0" dir="r" state="m"/>
    <connection from="B1A1" to="A1A0" fromLane="1" toLane="1" via=":A1_3_0" dir="l" state="m"/>
    <connection from="B1B0" to="B0A0" fromLane="1" toLane="1" via=":B0_0_0" dir="r" state="m"/>
    <connection from="B1B0" to="B0C0" fromLane="1" toLane="1" via=":B0_1_0" dir="l" state="m"/>
    <connection from="B1B2" to="B2C2" fromLane="1" toLane="1" via=":B2_2_0" dir="r" state="m"/>
    <connection from="B1B2" to="B2A2" fromLane="1" toLane="1" via=":B2_3_0" dir="l" state="m"/>
    <connection from="B1C1" to="C1C0" fromLane="1" toLane="1" via=":C1_4_0" dir="r" state="m"/>
    <connection from="B1C1" to="C1C2" fromLane="1" toLane="1" via=":C1_5_0" dir="l" state="m"/>
    <connection from="B2A2" to="A2A1" fromLane="1" toLane="1" via=":A2_0_0" dir="l" state="M"/>
    <connection from="B2B1" to="B1A1" fromLane="1" toLane="1" via=":B1_0_0" dir="r" state="m"/>
    <connection from="B2B1" to="B1B0" fromLane="1" toLane="1" via=":B1_1_0" dir="s" state="m"/>
    <connection from="B2B1" to="B1C1" fromLane="1" toLane="1" via=":B1_2_0" dir="l" state="m"/>
    <connection from="B2C2" to="C2C1" fromLane="1" toLane="1" via=":C2_1_0" dir="r" state="m"/>
    <connection from="C0B0" to="B0B1" fromLane="1" toLane="1" via=":B0_2_0" dir="r" state="m"/>
    <connection from="C0B0" to="B0A0" fromLane="1" toLane="1" via=":B0_3_0" dir="s" state="M"/>
    <connection from="C0C1" to="C1C2" fromLane="1" toLane="1" via=":C1_2_0" dir="s" state="m"/>
    <connection from="C0C1" to="C1B1" fromLane="1" toLane="1" via=":C1_3_0" dir="l" state="m"/>
    <connection from="C1B1" to="B1B2" fromLane="1" toLane="1" via=":B1_3_0" dir="r" state="m"/>
    <connection from="C1B1" to="B1A1" fromLane="1" toLane="1" via=":B1_4_0" dir="s" state="M"/>
    <connection from="C1B1" to="B1B0" fromLane="1" toLane="1" via=":B1_5_0" dir="l" state="m"/>
    <connection from="C1C0" to="C0B0" fromLane="1" toLane="1" via=":C0_0_0" dir="r" state="M"/>
    <connection from="C1C2" to="C2B2" fromLane="1" toLane="1" via=":C2_0_0" dir="l" state="M"/>
    <connection from="C2B2" to="B2A2" fromLane="1" toLane="1" via=":B2_0_0" dir="s" state="M"/>
    <connection from="C2B2" to="B2B1" fromLane="1" toLane="1" via=":B2_1_0" dir="l" state="m"/>
    <connection from="C2C1" to="C1B1" fromLane="1" toLane="1" via=":C1_0_0" dir="r" state="m"/>
    <connection from="C2C1" to="C1C0" fromLane="1" toLane="1" via=":C1_1_0" dir="s" state="m"/>

    <connection from=":A0_0" to="A0B0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A0_1" to="A0A1" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":A1_0" to="A1A0" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":A1_1" to="A1B1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A1_2" to="A1A2" fromLane="0" toLane="1" via=":A1_6_0" dir="r" state="m"/>
    <connection from=":A1_6" to="A1A2" fromLane="0" toLane="1" dir="r" state="m"/>
    <connection from=":A1_3" to="A1A0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A1_4" to="A1B1" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":A1_5" to="A1A2" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":A2_0" to="A2A1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A2_1" to="A2B2" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":B0_0" to="B0A0" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":B0_1" to="B0C0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B0_2" to="B0B1" fromLane="0" toLane="1" via=":B0_6_0" dir="r" state="m"/>
    <connection from=":B0_6" to="B0B1" fromLane="0" toLane="1" dir="r" state="m"/>
    <connection from=":B0_3" to="B0A0" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":B0_4" to="B0C0" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":B0_5" to="B0B1" fromLane="0" toLane="1" via=":B0_7_0" dir="l" state="m"/>
    <connection from=":B0_7" to="B0B1" fromLane="0" toLane="1" dir="l" state="m"/>
    <connection from=":B1_0" to="B1A1" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":B1_1" to="B1B0" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":B1_2" to="B1C1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B1_3" to="B1B2" fromLane="0" toLane="1" via=":B1_12_0" dir="r" state="m"/>
    <connection from=":B1_12" to="B1B2" fromLane="0" toLane="1" dir="r" state="m"/>
    <connection from=":B1_4" to="B1A1" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":B1_5" to="B1B0" fromLane="0" toLane="1" via=":B1_13_0" dir="l" state="m"/>
    <connection from=":B1_13" to="B1B0" fromLane="0" toLane="1" dir="l" state="m"/>
    <connection from=":B1_6" to="B1C1" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":B1_7" to="B1B2" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":B1_8" to="B1A1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B1_9" to="B1B0" fromLane="0" toLane="1" via=":B1_14_0" dir="r" state="m"/>
    <connection from=":B1_14" to="B1B0" fromLane="0" toLane="1" dir="r" state="m"/>
    <connection from=":B1_10" to="B1C1" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":B1_11" to="B1B2" fromLane="0" toLane="1" via=":B1_15_0" dir="l" state="m"/>
    <connection from=":B1_15" to="B1B2" fromLane="0" toLane="1" dir="l" state="m"/>
    <connection from=":B2_0" to="B2A2" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":B2_1" to="B2B1" fromLane="0" toLane="1" via=":B2_6_0" dir="l" state="m"/>
    <connection from=":B2_6" to="B2B1" fromLane="0" toLane="1" dir="l" state="m"/>
    <connection from=":B2_2" to="B2C2" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":B2_3" to="B2A2" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B2_4" to="B2B1" fromLane="0" toLane="1" via=":B2_7_0" dir="r" state="m"/>
    <connection from=":B2_7" to="B2B1" fromLane="0" toLane="1" dir="r" state="m"/>
    <connection from=":B2_5" to="B2C2" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C0_0" to="C0B0" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C0_1" to="C0C1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C1_0" to="C1B1" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C1_1" to="C1C0" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C1_2" to="C1C2" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C1_3" to="C1B1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C1_4" to="C1C0" fromLane="0" toLane="1" via=":C1_6_0" dir="r" state="m"/>
    <connection from=":C1_6" to="C1C0" fromLane="0" toLane="1" dir="r" state="m"/>
    <connection from=":C1_5" to="C1C2" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C2_0" to="C2B2" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C2_1" to="C2C1" fromLane="0" toLane="1" dir="r" state="M"/>

    <connection from=":A0_c0" to=":A0_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A0_w0" to="A0B0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A1A0" to=":A0_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A0_w1" to=":A0_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":A0_w1" to="A0A1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B0A0" to=":A0_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A1_c0" to=":A1_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A1_c1" to=":A1_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A1_c2" to=":A1_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A1_w0" to=":A1_c2" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":A1_w0" to="A1A0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A2A1" to=":A1_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A1_w1" to=":A1_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":A1_w1" to="A1A2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B1A1" to=":A1_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A1_w2" to=":A1_c1" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":A1_w2" to="A1B1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A0A1" to=":A1_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A2_c0" to=":A2_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A2_w0" to="A2A1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B2A2" to=":A2_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A2_w1" to=":A2_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":A2_w1" to="A2B2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A1A2" to=":A2_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_c0" to=":B0_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_c1" to=":B0_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_c2" to=":B0_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_w0" to=":B0_c2" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B0_w0" to="B0A0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B1B0" to=":B0_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_w1" to=":B0_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B0_w1" to="B0B1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C0B0" to=":B0_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_w2" to=":B0_c1" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B0_w2" to="B0C0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A0B0" to=":B0_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_c0" to=":B1_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_c1" to=":B1_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_c2" to=":B1_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_c3" to=":B1_w3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_w0" to=":B1_c3" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B1_w0" to="B1A1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B2B1" to=":B1_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_w1" to=":B1_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B1_w1" to="B1B2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C1B1" to=":B1_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_w2" to=":B1_c1" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B1_w2" to="B1C1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B0B1" to=":B1_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B1_w3" to=":B1_c2" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B1_w3" to="B1B0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A1B1" to=":B1_w3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B2_c0" to=":B2_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B2_c1" to=":B2_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B2_c2" to=":B2_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B2_w0" to=":B2_c2" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B2_w0" to="B2A2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C2B2" to=":B2_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B2_w1" to=":B2_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B2_w1" to="B2C2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B1B2" to=":B2_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B2_w2" to=":B2_c1" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":B2_w2" to="B2B1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="A2B2" to=":B2_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0_c0" to=":C0_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0_w0" to="C0B0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C1C0" to=":C0_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0_w1" to=":C0_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":C0_w1" to="C0C1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B0C0" to=":C0_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C1_c0" to=":C1_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C1_c1" to=":C1_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C1_c2" to=":C1_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C1_w0" to=":C1_c2" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":C1_w0" to="C1B1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C2C1" to=":C1_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C1_w1" to=":C1_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":C1_w1" to="C1C2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C0C1" to=":C1_w1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C1_w2" to=":C1_c1" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":C1_w2" to="C1C0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B1C1" to=":C1_w2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C2_c0" to=":C2_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C2_w0" to="C2B2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="C1C2" to=":C2_w0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C2_w1" to=":C2_c0" fromLane="0" toLane="0" dir="s" state="m"/>
    <connection from=":C2_w1" to="C2C1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from="B2C2" to=":C2_w1" fromLane="0" toLane="0" dir="s" state="M"/>
</net>
