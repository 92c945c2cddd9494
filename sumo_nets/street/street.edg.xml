<?xml version="1.0" encoding="UTF-8"?>
<!-- Eastbound W2C C2D D2E, westbound E2D D2C C2W: 2 vehicle lanes each (3.2 m) and a 2.0 m
     sidewalk as lane 0 (sidewalkWidth), so the vehicle lanes are 1 (right) and 2 (left). -->
<edges>
    <edge id="W2C" from="W" to="C" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="C2D" from="C" to="D" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="D2E" from="D" to="E" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="E2D" from="E" to="D" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="D2C" from="D" to="C" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="C2W" from="C" to="W" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
</edges>
