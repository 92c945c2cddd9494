<?xml version="1.0" encoding="UTF-8"?>
<!-- A straight street along +x: W (x=0) to E (x=400). C (x=200) and D (x=300) hold the
     pedestrian crossings (street.con.xml). -->
<nodes>
    <node id="W" x="0.0" y="0.0" type="priority"/>
    <node id="C" x="200.0" y="0.0" type="priority"/>
    <node id="D" x="300.0" y="0.0" type="priority"/>
    <node id="E" x="400.0" y="0.0" type="priority"/>
</nodes>
