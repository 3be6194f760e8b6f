<?xml version="1.0" encoding="UTF-8"?>
<!-- Three lanes eastbound at 33.3 m/s (120 km/h). -->
<edges>
    <edge id="main" from="west" to="east" numLanes="3" speed="33.33"/>
</edges>
