<?xml version="1.0" encoding="UTF-8"?>
<!-- A roadside parking area on cross.net.xml's C2E_1, 60-100 m from the junction: four
     spaces of 10 m (tests/road_probe.py's "parking" scenario ends the column's route there). -->
<additional>
    <parkingArea id="pa" lane="C2E_1" startPos="60" endPos="100" roadsideCapacity="4"/>
</additional>
