"""Plain textbook implementations the kernels are tested against.

Each module here is written to be read beside the book it cites: one quaternion (or one
vector) at a time, matrices spelled out as printed, no tables, no vectorisation tricks,
no speed. The package's kernels are held to these, to scipy/filterpy/astropy and to
invariants; these are never imported by the package itself.

Sources: Markley & Crassidis, *Fundamentals of Spacecraft Attitude Determination and
Control* (Springer, 2014); Wie, *Space Vehicle Dynamics and Control* (AIAA, 2nd ed. 2008);
Shepperd, "Quaternion from rotation matrix", J. Guidance and Control 1(3), 1978.
"""
