<?xml version="1.0" encoding="UTF-8"?>
<!-- A straight road along +x from W (0, 0) to E (303, 3.3): its lanes shift 3.3 m to the
     left between x = 150 and x = 153 (the edge's shape, shift.edg.xml). -->
<nodes>
    <node id="W" x="0.0" y="0.0" type="priority"/>
    <node id="E" x="303.0" y="3.3" type="priority"/>
</nodes>
