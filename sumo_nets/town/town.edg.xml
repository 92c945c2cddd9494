<?xml version="1.0" encoding="UTF-8"?>
<!-- Edge "XY" runs from node X to node Y; every street has an edge each way. One 3.2 m
     vehicle lane (index 1) and a 2.0 m sidewalk (lane 0, sidewalkWidth) per edge. East-west
     streets (rows) have priority 3 and are the main roads; north-south streets priority 2. -->
<edges>
    <edge id="A0B0" from="A0" to="B0" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="B0A0" from="B0" to="A0" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="B0C0" from="B0" to="C0" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="C0B0" from="C0" to="B0" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="A1B1" from="A1" to="B1" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="B1A1" from="B1" to="A1" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="B1C1" from="B1" to="C1" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="C1B1" from="C1" to="B1" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="A2B2" from="A2" to="B2" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="B2A2" from="B2" to="A2" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="B2C2" from="B2" to="C2" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="C2B2" from="C2" to="B2" numLanes="1" speed="13.89" priority="3" sidewalkWidth="2.0"/>
    <edge id="A0A1" from="A0" to="A1" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="A1A0" from="A1" to="A0" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="A1A2" from="A1" to="A2" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="A2A1" from="A2" to="A1" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="B0B1" from="B0" to="B1" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="B1B0" from="B1" to="B0" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="B1B2" from="B1" to="B2" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="B2B1" from="B2" to="B1" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="C0C1" from="C0" to="C1" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="C1C0" from="C1" to="C0" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="C1C2" from="C1" to="C2" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
    <edge id="C2C1" from="C2" to="C1" numLanes="1" speed="13.89" priority="2" sidewalkWidth="2.0"/>
</edges>
