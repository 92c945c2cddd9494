<?xml version="1.0" encoding="UTF-8"?>
<!-- An open area for the paper's runs: one wide road across it; controlled vehicles leave it
     (moveToXY with keepRoute=2) and drive off-road. -->
<nodes>
    <node id="west" x="-200.0" y="0.0"/>
    <node id="east" x="400.0" y="0.0"/>
</nodes>
