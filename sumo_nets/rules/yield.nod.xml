<nodes>
    <node id="C" x="0" y="0" type="priority"/>
    <node id="W" x="-150" y="0" type="priority"/>
    <node id="E" x="150" y="0" type="priority"/>
    <node id="S" x="0" y="-150" type="priority"/>
    <node id="N" x="0" y="150" type="priority"/>
</nodes>
