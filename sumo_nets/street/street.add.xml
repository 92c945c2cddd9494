<?xml version="1.0" encoding="UTF-8"?>
<!-- Roadside parking beside the eastbound right lane W2C_1 (centre line y = -4.8, 3.2 m wide).
     SUMO places each lot beside the lane, shifted right by lane width / 2 + width / 2
     = 1.6 + 1.0 = 2.6 m, i.e. centred on y = -7.4: over the 2 m south sidewalk W2C_0.
     A roadside lot is (endPos - startPos) / roadsideCapacity = 10 m long; a parked car's front
     bumper sits at its lot's end (lot i of an area ends at startPos + 10 (i + 1)). -->
<additional>
    <parkingArea id="pa_w2c_a" lane="W2C_1" startPos="60" endPos="90" roadsideCapacity="3"
                 width="2.0"/>
    <parkingArea id="pa_w2c_b" lane="W2C_1" startPos="110" endPos="120" roadsideCapacity="1"
                 width="2.0"/>
    <parkingArea id="pa_w2c_c" lane="W2C_1" startPos="140" endPos="180" roadsideCapacity="4"
                 width="2.0"/>
</additional>
