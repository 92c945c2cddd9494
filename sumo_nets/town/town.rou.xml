<?xml version="1.0" encoding="UTF-8"?>
<!-- The town scenario: parked cars (parked from t = 0.2 s, all run), 45 background cars on
     fixed routes (one every 2.5 s from t = 1 s to t = 111 s, cycling bg_r0 .. bg_r9; no
     background route uses A0B0, the platoon's first edge, nor A1A0, which only leads
     there), six pedestrians (crossing at B0, B1, C1; none walks past a parked car: those
     stand over the sidewalks of A0B0, B0B1, B1B2), and the platoon's vType and route.
     No platoon vehicles: the controller adds them (see sumo_nets/README.md for departLane
     and departPos). -->
<routes>
    <vType id="platoon_car" vClass="passenger" length="5" width="1.8" maxSpeed="13.9"
           accel="2.6" decel="4.5"/>
    <vType id="parked_car" vClass="passenger" length="5" width="1.8"/>
    <vType id="bg_car" vClass="passenger" length="5" width="1.8" color="0,0.6,1"/>

    <!-- East along the south street, left (north) at B0, straight over B1, right (east)
         at B2. -->
    <route id="platoon_route" edges="A0B0 B0B1 B1B2 B2C2"/>
    <route id="bg_r0" edges="C0B0 B0A0 A0A1 A1A2"/>
    <route id="bg_r1" edges="A2B2 B2C2 C2C1 C1C0"/>
    <route id="bg_r2" edges="C1B1 B1A1 A1A2"/>
    <route id="bg_r3" edges="A1B1 B1C1 C1C2"/>
    <route id="bg_r4" edges="B2B1 B1B0 B0C0 C0C1"/>
    <route id="bg_r5" edges="C0C1 C1B1 B1B2 B2A2"/>
    <route id="bg_r6" edges="A1B1 B1B2 B2C2 C2C1"/>
    <route id="bg_r7" edges="C2B2 B2B1 B1B0 B0A0 A0A1"/>
    <route id="bg_r8" edges="A2A1 A1B1 B1C1 C1C0"/>
    <route id="bg_r9" edges="C1C2 C2B2 B2B1 B1A1"/>

    <!-- In departure order (SUMO needs the file sorted by depart). -->
    <vehicle id="parked_0" type="parked_car" depart="0" departLane="1" departPos="65" departSpeed="0">
        <route edges="A0B0"/>
        <stop parkingArea="pa_A0B0" duration="100000"/>
    </vehicle>
    <vehicle id="parked_1" type="parked_car" depart="0" departLane="1" departPos="85" departSpeed="0">
        <route edges="A0B0"/>
        <stop parkingArea="pa_A0B0" duration="100000"/>
    </vehicle>
    <vehicle id="parked_2" type="parked_car" depart="0" departLane="1" departPos="95" departSpeed="0">
        <route edges="A0B0"/>
        <stop parkingArea="pa_A0B0" duration="100000"/>
    </vehicle>
    <vehicle id="parked_3" type="parked_car" depart="0" departLane="1" departPos="40" departSpeed="0">
        <route edges="B0B1"/>
        <stop parkingArea="pa_B0B1" duration="100000"/>
    </vehicle>
    <vehicle id="parked_4" type="parked_car" depart="0" departLane="1" departPos="60" departSpeed="0">
        <route edges="B0B1"/>
        <stop parkingArea="pa_B0B1" duration="100000"/>
    </vehicle>
    <vehicle id="parked_5" type="parked_car" depart="0" departLane="1" departPos="40" departSpeed="0">
        <route edges="B1B2"/>
        <stop parkingArea="pa_B1B2" duration="100000"/>
    </vehicle>
    <person id="ped_0" depart="0" departPos="30">
        <walk from="B0C0" to="C0B0" arrivalPos="70"/>
    </person>
    <vehicle id="bg_00" type="bg_car" route="bg_r0" depart="1.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_01" type="bg_car" route="bg_r1" depart="3.5" departLane="best" departSpeed="max"/>
    <person id="ped_1" depart="5" departPos="60">
        <walk from="A1B1" to="B1B2" arrivalPos="10"/>
    </person>
    <vehicle id="bg_02" type="bg_car" route="bg_r2" depart="6.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_03" type="bg_car" route="bg_r3" depart="8.5" departLane="best" departSpeed="max"/>
    <person id="ped_2" depart="10" departPos="80">
        <walk from="C1B1" to="B1B0" arrivalPos="50"/>
    </person>
    <vehicle id="bg_04" type="bg_car" route="bg_r4" depart="11.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_05" type="bg_car" route="bg_r5" depart="13.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_06" type="bg_car" route="bg_r6" depart="16.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_07" type="bg_car" route="bg_r7" depart="18.5" departLane="best" departSpeed="max"/>
    <person id="ped_3" depart="20" departPos="80">
        <walk from="B2A2" to="A1B1" arrivalPos="30"/>
    </person>
    <vehicle id="bg_08" type="bg_car" route="bg_r8" depart="21.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_09" type="bg_car" route="bg_r9" depart="23.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_10" type="bg_car" route="bg_r0" depart="26.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_11" type="bg_car" route="bg_r1" depart="28.5" departLane="best" departSpeed="max"/>
    <person id="ped_4" depart="30" departPos="10">
        <walk from="B1C1" to="C1C0" arrivalPos="50"/>
    </person>
    <vehicle id="bg_12" type="bg_car" route="bg_r2" depart="31.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_13" type="bg_car" route="bg_r3" depart="33.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_14" type="bg_car" route="bg_r4" depart="36.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_15" type="bg_car" route="bg_r5" depart="38.5" departLane="best" departSpeed="max"/>
    <person id="ped_5" depart="40" departPos="90">
        <walk from="C0C1" to="B2B1" arrivalPos="30"/>
    </person>
    <vehicle id="bg_16" type="bg_car" route="bg_r6" depart="41.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_17" type="bg_car" route="bg_r7" depart="43.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_18" type="bg_car" route="bg_r8" depart="46.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_19" type="bg_car" route="bg_r9" depart="48.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_20" type="bg_car" route="bg_r0" depart="51.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_21" type="bg_car" route="bg_r1" depart="53.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_22" type="bg_car" route="bg_r2" depart="56.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_23" type="bg_car" route="bg_r3" depart="58.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_24" type="bg_car" route="bg_r4" depart="61.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_25" type="bg_car" route="bg_r5" depart="63.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_26" type="bg_car" route="bg_r6" depart="66.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_27" type="bg_car" route="bg_r7" depart="68.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_28" type="bg_car" route="bg_r8" depart="71.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_29" type="bg_car" route="bg_r9" depart="73.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_30" type="bg_car" route="bg_r0" depart="76.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_31" type="bg_car" route="bg_r1" depart="78.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_32" type="bg_car" route="bg_r2" depart="81.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_33" type="bg_car" route="bg_r3" depart="83.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_34" type="bg_car" route="bg_r4" depart="86.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_35" type="bg_car" route="bg_r5" depart="88.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_36" type="bg_car" route="bg_r6" depart="91.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_37" type="bg_car" route="bg_r7" depart="93.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_38" type="bg_car" route="bg_r8" depart="96.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_39" type="bg_car" route="bg_r9" depart="98.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_40" type="bg_car" route="bg_r0" depart="101.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_41" type="bg_car" route="bg_r1" depart="103.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_42" type="bg_car" route="bg_r2" depart="106.0" departLane="best" departSpeed="max"/>
    <vehicle id="bg_43" type="bg_car" route="bg_r3" depart="108.5" departLane="best" departSpeed="max"/>
    <vehicle id="bg_44" type="bg_car" route="bg_r4" depart="111.0" departLane="best" departSpeed="max"/>
</routes>
