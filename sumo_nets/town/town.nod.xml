<?xml version="1.0" encoding="UTF-8"?>
<!-- A 3 x 3 town grid, 120 m blocks: node <column><row>, columns A, B, C at x = 0, 120, 240,
     rows 0, 1, 2 at y = 0, 120, 240. All priority junctions (no traffic lights). -->
<nodes>
    <node id="A0" x="0.0" y="0.0" type="priority"/>
    <node id="B0" x="120.0" y="0.0" type="priority"/>
    <node id="C0" x="240.0" y="0.0" type="priority"/>
    <node id="A1" x="0.0" y="120.0" type="priority"/>
    <node id="B1" x="120.0" y="120.0" type="priority"/>
    <node id="C1" x="240.0" y="120.0" type="priority"/>
    <node id="A2" x="0.0" y="240.0" type="priority"/>
    <node id="B2" x="120.0" y="240.0" type="priority"/>
    <node id="C2" x="240.0" y="240.0" type="priority"/>
</nodes>
