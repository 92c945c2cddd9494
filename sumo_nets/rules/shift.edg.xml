<?xml version="1.0" encoding="UTF-8"?>
<!-- One edge, 2 vehicle lanes (3.2 m), no sidewalk: lane 0 (right) and 1 (left). Its centre
     line runs straight to x = 150, moves 3.3 m to the left (+y) over the next 3 m, and runs
     straight again to x = 303. -->
<edges>
    <edge id="W2E" from="W" to="E" numLanes="2" speed="13.89"
          shape="0.0,0.0 150.0,0.0 153.0,3.3 303.0,3.3"/>
</edges>
