"""SSP 1.0 packages of the glide FMU, alone or in a loop with the PI pitch controller: a co-simulation system
in one file.

:func:`build_ssp` writes a System Structure and Parameterization package (SSP 1.0, the version libcosim reads
with ``CosimExecution.from_ssp_file``): a zip ``.ssp`` holding

* ``SystemStructure.ssd``: the system with the component ``glider`` (the species' FMI 2 co-simulation FMU,
  Python-based or, with ``native=True``, the generated-C one) and, with ``controller=True``, the component
  ``controller`` (the PI pitch controller FMU, designed by :func:`glidecore.fmu.controller.design_pi` as
  ``glide fmu build-controller`` does), their connectors (inputs and outputs, with units), the connections
  glider.gamma -> controller.gamma and controller.pitch -> glider.pitch (those of the closed-loop scenario),
  the units (``ssd:Units``, from the FMUs' unit definitions) and the default experiment, with the step in
  the Open Simulation Platform's annotation (``osp:FixedStepAlgorithm``) that libcosim reads;
* ``resources/glider.ssv`` (and ``resources/controller.ssv``): the parameter sets, bound to their
  component by an ``ssd:ParameterBinding``: the species' sizes (mass, area, chord, rho, g), the launch (x0,
  z0, vx0, vz0), ``rescaled``, ``strict``, the pitch (glider alone) and the gains (kp, ki, gamma_ref,
  pitch_trim, pitch_min, pitch_max), each with its unit, the units defined in ``ssv:Units``;
* ``resources/<species>_fmi2.fmu`` (or ``<species>_native_fmi2.fmu``) and ``resources/glide_pi_controller.fmu``.

What libcosim (libcosimpy 0.0.6) reads, from its sources (``src/cosim/ssp/ssp_parser.cpp``,
``ssp_loader.cpp``): element names with their literal prefixes ``ssd:``, ``ssc:``, ``ssv:``, ``osp:`` (so
glide writes exactly these); every child of ``ssd:Elements`` as an FMU component; connectors with a type
element; one parameter set per component (the first ``ssd:ParameterBinding``; ``prefix`` is ignored); a
parameter that the FMU does not have, or of another type, is skipped with only a logged warning; an
``ssv:Enumeration`` or ``ssv:Binary`` parameter aborts the process; FMI 2 co-simulation FMUs only.
:func:`read_ssp` checks all of this before a file is handed to libcosim.

FMI 3: SSP 1.0 (2019) predates FMI 3.0 (2022); FMI 3 components came with SSP 2.0, which libcosim 0.0.6
does not read, and libcosim runs FMI 2 co-simulation only. So ``fmi=3`` is refused with a message saying so,
rather than writing a package that no SSP 1.0 tool can run.

:func:`read_ssp` reads an ``.ssp`` (glide's or hand-edited) as untrusted data: the archive's size, its number
of members and their unpacked sizes are bounded; every member is resolved under a temporary folder with
:func:`glidecore.io.paths.under` (no absolute names, no ``..``, no links, no duplicates); XML with a DOCTYPE is
refused; every element libcosim reads is checked against the FMUs' model descriptions, and an error
(:class:`~glidecore.errors.DataFileError`) names the file, the member and the element.

The package: :mod:`.names` (the SSP names glide writes), :mod:`.write` (:func:`build_ssp`) and :mod:`.read`
(:func:`read_ssp`, the FMUs' model descriptions, the bounds on what is read).
"""

from __future__ import annotations

from .names import FMI3_REFUSED, NS, SSP_VERSION
from .read import SspComponent, SspInfo, read_ssp
from .write import build_ssp, ssp_filename, ssp_target

__all__ = ["build_ssp", "read_ssp", "ssp_filename", "ssp_target", "SspInfo", "SspComponent", "SSP_VERSION",
           "FMI3_REFUSED", "NS"]
