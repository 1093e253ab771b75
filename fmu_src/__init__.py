"""The FMU slave sources of glide (installed with the wheel as ``glidecore.fmu_src``)."""
