<?xml version="1.0" encoding="UTF-8"?>
<!-- A straight highway of 3 km along +x (netconvert builds the network at run time). -->
<nodes>
    <node id="west" x="0.0" y="0.0" type="priority"/>
    <node id="east" x="3000.0" y="0.0" type="priority"/>
</nodes>
