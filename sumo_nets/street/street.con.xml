<?xml version="1.0" encoding="UTF-8"?>
<!-- Zebra crossings (priority: vehicles yield) across the whole street: at C on its west side
     (over W2C and C2W), at D on its west side (over C2D and D2C). -->
<connections>
    <crossing node="C" edges="W2C C2W" priority="true" width="4.0"/>
    <crossing node="D" edges="C2D D2C" priority="true" width="4.0"/>
</connections>
