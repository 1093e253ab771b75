"""What the writer and the reader of SSP packages share: the SSP 1.0 names glide writes (namespaces and their
prefixes, the member and component names, the closed loop's connections) and the small texts of messages."""

from __future__ import annotations

import math


#: the SSP version glide writes (the one libcosim reads)
SSP_VERSION = "1.0"
#: SSP 1.0 namespaces and the Open Simulation Platform's annotation namespace, with the prefixes libcosim needs
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
OSP_ANNOTATION = "com.opensimulationplatform"
SSD_NAME = "SystemStructure.ssd"
FMU_TYPE = "application/x-fmu-sharedlibrary"
GLIDER, CONTROLLER = "glider", "controller"
#: the connections of the closed loop (those of glidecore.scenarios.closed_loop): (from, output) -> (to, input)
LOOP = (((GLIDER, "gamma"), (CONTROLLER, "gamma")), ((CONTROLLER, "pitch"), (GLIDER, "pitch")))

#: the controller's pitch limits (rad; those of glidecore.fmu.controller.build_controller)
PITCH_LIMITS = (-math.pi / 4, math.pi / 4)

#: the message that refuses fmi=3 (--fmi 3): SSP 1.0 predates FMI 3
FMI3_REFUSED = ("--fmi 3: glide writes SSP 1.0, the version libcosim reads, and SSP 1.0 predates FMI 3.0 "
                "(FMI 3 components came with SSP 2.0); libcosim also runs FMI 2 co-simulation FMUs only. Use "
                "--fmi 2 (the default; --native for the generated-C FMU); the FMI 3 FMUs themselves are built by "
                "`glide fmu build SPECIES --fmi 3`")

_TYPES = ("Real", "Integer", "Boolean", "String")


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _short(tag: str) -> str:
    """``{uri}Tag`` as ``prefix:Tag`` for messages."""
    if tag.startswith("{"):
        uri, local = tag[1:].split("}", 1)
        for p, u in NS.items():
            if u == uri:
                return f"{p}:{local}"
        return local
    return tag


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _an(word: str) -> str:
    """``word`` with its article: 'an input', 'a parameter'."""
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def _mib(n: float) -> str:
    return f"{n / 2**20:.3g} MiB"


def _num(x: float) -> str:
    """A float as the shortest text that reads back as the same double (``repr``)."""
    return repr(float(x))
