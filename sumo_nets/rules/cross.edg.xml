<?xml version="1.0" encoding="UTF-8"?>
<!-- Every arm both ways: 2 vehicle lanes (3.2 m) and a 2.0 m sidewalk as lane 0
     (sidewalkWidth), so the vehicle lanes are 1 (right) and 2 (left). -->
<edges>
    <edge id="W2C" from="W" to="C" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="C2E" from="C" to="E" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="E2C" from="E" to="C" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="C2W" from="C" to="W" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="S2C" from="S" to="C" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="C2N" from="C" to="N" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="N2C" from="N" to="C" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
    <edge id="C2S" from="C" to="S" numLanes="2" speed="13.89" sidewalkWidth="2.0"/>
</edges>
