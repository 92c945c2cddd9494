<?xml version="1.0" encoding="UTF-8"?>
<!-- One signalised 4-arm junction C at (0, 0); arms 160 m long to dead ends W, S, N, and 260 m to E (the exit, where a split column re-forms). -->
<nodes>
    <node id="C" x="0.0" y="0.0" type="traffic_light" tlType="static"/>
    <node id="W" x="-160.0" y="0.0" type="priority"/>
    <node id="E" x="260.0" y="0.0" type="priority"/>
    <node id="S" x="0.0" y="-160.0" type="priority"/>
    <node id="N" x="0.0" y="160.0" type="priority"/>
</nodes>
