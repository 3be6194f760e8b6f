<?xml version="1.0" encoding="UTF-8"?>
<!-- A flow of cars entering at the west end and leaving at the east end (~100 s each). -->
<routes>
    <vType id="car" length="4.5" minGap="2.5" maxSpeed="36.0" accel="2.6" decel="4.5" sigma="0.5"/>
    <route id="eastbound" edges="main"/>
    <flow id="cars" type="car" route="eastbound" begin="0" end="3600" vehsPerHour="1800"
          departLane="random" departSpeed="random" departPos="base"/>
</routes>
