<?xml version="1.0" encoding="UTF-8"?>
<!-- The street scenario: parked cars (parked from the second step on, for the whole run),
     pedestrians crossing on the zebras at C (x = 200) and D (x = 300) between t = 5 s and
     t = 40 s, pedestrians walking along the sidewalks, and the platoon's vType and route.
     No platoon vehicles: the controller adds them (see sumo_nets/README.md for departLane and
     departPos). Lane position -> x: W2C x = pos, C2D x = 202 + pos, D2E x = 302 + pos;
     C2W x = 198 - pos, D2C x = 298 - pos, E2D x = 400 - pos. -->
<routes>
    <vType id="platoon_car" vClass="passenger" length="5" width="1.8" maxSpeed="13.9"
           accel="2.6" decel="4.5"/>
    <vType id="parked_car" vClass="passenger" length="5" width="1.8"/>

    <route id="platoon_route" edges="W2C C2D D2E"/>
    <route id="park_route" edges="W2C"/>

    <!-- Parked cars: inserted at their lot's end (departPos) and parked from the next step on
         (isStoppedParking from t = 0.2 s).
         Their front bumpers stand at x = 70, 90, 120, 160, 180 (lots pa_w2c_a#0, pa_w2c_a#2,
         pa_w2c_b#0, pa_w2c_c#1, pa_w2c_c#3), centre line y = -7.4. -->
    <vehicle id="parked_0" type="parked_car" route="park_route" depart="0" departLane="1"
             departPos="70" departSpeed="0">
        <stop parkingArea="pa_w2c_a" duration="100000"/>
    </vehicle>
    <vehicle id="parked_1" type="parked_car" route="park_route" depart="0" departLane="1"
             departPos="90" departSpeed="0">
        <stop parkingArea="pa_w2c_a" duration="100000"/>
    </vehicle>
    <vehicle id="parked_2" type="parked_car" route="park_route" depart="0" departLane="1"
             departPos="120" departSpeed="0">
        <stop parkingArea="pa_w2c_b" duration="100000"/>
    </vehicle>
    <vehicle id="parked_3" type="parked_car" route="park_route" depart="0" departLane="1"
             departPos="160" departSpeed="0">
        <stop parkingArea="pa_w2c_c" duration="100000"/>
    </vehicle>
    <vehicle id="parked_4" type="parked_car" route="park_route" depart="0" departLane="1"
             departPos="180" departSpeed="0">
        <stop parkingArea="pa_w2c_c" duration="100000"/>
    </vehicle>

    <!-- Pedestrians, in departure order (SUMO needs the file sorted by depart):
         walk_*: along the sidewalks (on the south side only where no car is parked: the parked
         cars stand over the south sidewalk between x = 65 and x = 180);
         cross_c_*, cross_d_*: across the whole street (4 vehicle lanes) on the zebra at C
         (x = 200) or D (x = 300), each on the crossing for about 10 s between t = 5 and 40 s. -->
    <person id="walk_n_0" depart="0" departPos="10">
        <walk from="E2D" to="C2W" arrivalPos="150"/>
    </person>
    <person id="walk_s_0" depart="0" departPos="90">
        <walk from="D2E" to="C2D" arrivalPos="20"/>
    </person>
    <person id="walk_s_1" depart="2" departPos="5">
        <walk from="W2C" to="W2C" arrivalPos="50"/>
    </person>
    <person id="cross_c_0" depart="3" departPos="196">
        <walk from="W2C" to="C2W" arrivalPos="8"/>
    </person>
    <person id="cross_d_0" depart="5" departPos="96">
        <walk from="C2D" to="E2D" arrivalPos="90"/>
    </person>
    <person id="cross_c_1" depart="10" departPos="4">
        <walk from="C2W" to="C2D" arrivalPos="15"/>
    </person>
    <person id="walk_n_1" depart="14" departPos="150">
        <walk from="C2W" to="E2D" arrivalPos="50"/>
    </person>
    <person id="cross_c_2" depart="16" departPos="6">
        <walk from="C2D" to="D2C" arrivalPos="88"/>
    </person>
    <person id="cross_d_1" depart="19" departPos="94">
        <walk from="E2D" to="C2D" arrivalPos="85"/>
    </person>
    <person id="cross_c_3" depart="22" departPos="90">
        <walk from="D2C" to="W2C" arrivalPos="196"/>
    </person>
    <person id="cross_d_2" depart="23" departPos="4">
        <walk from="D2E" to="D2C" arrivalPos="10"/>
    </person>
</routes>
