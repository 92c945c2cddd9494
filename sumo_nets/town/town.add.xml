<?xml version="1.0" encoding="UTF-8"?>
<!-- Roadside parking beside the vehicle lane (index 1) of three edges of the platoon's route.
     SUMO shifts each lot right of the lane by lane width / 2 + width / 2 = 1.6 + 1.0 = 2.6 m,
     which puts it over the edge's 2 m sidewalk (lane 0). Lots are
     (endPos - startPos) / roadsideCapacity = 10 m long; a parked car's front bumper stands at
     its lot's end. Lane positions: A0B0_1 x = 5.2 + pos (y = -1.6, lot line y = -4.2);
     B0B1_1 y = 11.2 + pos (x = 121.6, lot line x = 124.2); B1B2_1 y = 131.2 + pos
     (x = 121.6, lot line x = 124.2). -->
<additional>
    <parkingArea id="pa_A0B0" lane="A0B0_1" startPos="55" endPos="95" roadsideCapacity="4"
                 width="2.0"/>
    <parkingArea id="pa_B0B1" lane="B0B1_1" startPos="30" endPos="70" roadsideCapacity="4"
                 width="2.0"/>
    <parkingArea id="pa_B1B2" lane="B1B2_1" startPos="20" endPos="40" roadsideCapacity="2"
                 width="2.0"/>
</additional>
