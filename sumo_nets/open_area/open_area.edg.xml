<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="WE" from="west" to="east" numLanes="1" speed="30.0"/>
</edges>
