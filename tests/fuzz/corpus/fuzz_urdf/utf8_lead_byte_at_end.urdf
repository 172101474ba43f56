<?xml version="1.0"?>
<!-- The standard-DH PUMA 560 of DESIGN.md, written by hand from the DH table
     (a, alpha, d): (0, 90, 0.67183) (0.4318, 0, 0) (0.0203, -90, 0.15005)
     (0, 90, 0.4318) (0, -90, 0) (0, 0, 0), no offsets.
     Link i's frame is DH frame i-1 turned by q_i: joint i's origin is the
     fixed part Tz(d) Tx(a) Rx(alpha) of DH row i-1, its axis z. The fixed
     joint to "flange" carries row 6 (identity), so base_link = DH frame 0 and
     flange = DH frame 6. Limits, speeds and radii as RobotModel::puma560(). -->
<robot name="puma560_urdсссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссссс<?xml сссссссvс