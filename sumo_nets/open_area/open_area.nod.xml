<?xml version="1.0" encoding="UTF-8"?>
<!-- An open area: one ordinary lane far south of the paper's runs, where vehicles depart
     before they are placed off-road (moveToXY, keepRoute=2) in the empty plane round (0, 0). -->
<nodes>
    <node id="west" x="-300.0" y="-300.0"/>
    <node id="east" x="300.0" y="-300.0"/>
</nodes>
