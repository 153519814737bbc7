"""One compiled integrator for every hybrid system of flapmech (``integrator.py``) and the systems
it knows (``systems.py``): the wing on the ideal drive and the coupled drive train."""
