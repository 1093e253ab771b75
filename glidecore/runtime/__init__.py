"""The glide model that runs inside every Python FMU, importable here as any package.

* :mod:`~glidecore.runtime.system`: GlideSystem, the equations of motion (eq 2.3-2.6), the pitch input,
  the data-range and ground rules; the one home of the equations in Python;
* :mod:`~glidecore.runtime.tables`: the coefficients as exact piecewise polynomials (binary search and
  Horner, on floats and arrays);
* :mod:`~glidecore.runtime.stepping`: Dormand-Prince 5(4) on plain floats with events;
* :mod:`~glidecore.runtime.core`: the FMU's model (parameters, checks, one co-simulation step,
  model-exchange derivatives and events), shared by the FMI 2 and FMI 3 slaves;
* :mod:`~glidecore.runtime.reynolds`: a Reynolds family's curves as two-dimensional tables (alpha x ln Re), its
  glide system (CL, CD at Re = r |v|) and its FMU's model;
* :mod:`~glidecore.runtime.slave_common`: what both slaves do around the model (value references, call
  sequence, serialised states).

The package imports numpy and the standard library only, never the rest of glidecore: ``glide fmu build``
copies it, as it is, into each FMU (under a name unique to its content, ``glide_rt_<hash>``), and the
library itself uses the same modules. ``fmu_src/native/glide_core.h`` (installed as ``glidecore/fmu_src/native/``)
is its C port, tested equal.
"""
