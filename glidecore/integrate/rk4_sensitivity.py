"""RK4 with forward sensitivities: the glide of eq 2.3-2.4 driven by a parameterised pitch, by classical
Runge-Kutta on a fixed grid, and the exact derivatives of that discrete glide with respect to the pitch's
parameters and the launch state (the pitch-history fits, :mod:`glidecore.analysis.pitch_history`, whose
Jacobian they are: the sensitivities of the discrete glide, not of the ODE).

The steps run on plain floats (the system's scalar path) in the compiled kernel
(:func:`glidecore.kernels.drive_rk4`, the same loop in C, bit for bit) when the system's coefficients are exact
tables and kernels are on, else in the Python loop (:meth:`SensitivityDrive._run_python`); the choice is
:func:`glidecore.integrate.backend.run`'s, as for every integrator with a compiled twin.

The pitch is duck-typed, so that this layer imports nothing of the analyses: any object with

* ``n``: the number of its parameters;
* ``values(c, tau)``: the pitch (rad) at times ``tau`` (s, from the first sample) for parameters ``c``;
* ``basis(tau)``: d pitch / d c at times ``tau``, shape ``tau.shape + (n,)`` (independent of ``c``: the pitch
  is linear in its parameters),

e.g. the spline, constant and zero pitches of :mod:`glidecore.analysis.pitch_history.pitch`.
"""

from __future__ import annotations

import numpy as np

from .. import kernels
from ..errors import ParameterError
from ..runtime.system import GlideSystem
from . import backend


class SensitivityDrive:
    """The glide of eq 2.3-2.4 (GlideSystem, physical units; CL and CD held past the data range) driven by a
    parameterised pitch, by classical Runge-Kutta (RK4) with ``substeps`` steps per sample interval, and the
    exact derivatives of that discrete glide with respect to the parameters (the pitch parameters, then the
    launch velocity when it is fitted).

    The steps run on plain floats (the system's scalar path, as in an FMU); the sensitivities take the
    analytic linearisation (GlideSystem.linearization) at every stage at once and propagate
    S_{k+1} = Phi_k S_k + Gamma_k, the RK4 scheme differentiated stage by stage. With the film's 8 ms
    sampling and 2 substeps the discrete glide is within ~1e-9 of the adaptive integration (rtol 1e-10).

    Parameters
    ----------
    system : GlideSystem
        The model (physical units; its coefficients evaluated with ``outside='hold'``).
    tau : array_like
        Sample times (s, from the first sample), increasing.
    launch : array_like
        Launch state (x0, z0, vx0, vz0) in m and m/s; the components in ``free`` are replaced by parameters.
    fit_launch : bool
        Whether the launch velocity is a parameter (when ``free`` is not given).
    substeps : int
        RK4 steps per sample interval.
    free : sequence of int, optional
        Which launch components (indices into x0, z0, vx0, vz0) are parameters after the pitch's; default
        (2, 3) with ``fit_launch``, else none.
    """

    def __init__(self, system: GlideSystem, tau, launch, fit_launch: bool, substeps: int = 2, free=None):
        self.system = system
        self.tau = np.asarray(tau, float)
        self.launch = np.asarray(launch, float)  # x0, z0, vx0, vz0
        self.fit_launch = fit_launch
        # which launch components (of x0, z0, vx0, vz0) are parameters after the pitch's
        self.free = tuple(free) if free is not None else ((2, 3) if fit_launch else ())
        m = int(substeps)
        frac = np.arange(m) / m
        grid = (self.tau[:-1, None] + np.diff(self.tau)[:, None] * frac[None, :]).ravel()
        self.grid = np.append(grid, self.tau[-1])
        self.h = np.diff(self.grid)
        self.t_stage = (self.grid[:-1], self.grid[:-1] + 0.5 * self.h, self.grid[1:])
        self.samples = np.arange(0, self.grid.size, m)

    def run(self, pitch, c, p_launch, sens: bool = True):
        """States (n, 4) at the sample times and, with ``sens``, their derivatives (n, 4, P).

        ``pitch`` is any object with ``n``, ``values(c, tau)`` and ``basis(tau)`` (module docstring), ``c`` its
        parameters, ``p_launch`` the free launch components (``free``), P = pitch.n + len(free)."""
        th = [pitch.values(c, ts) for ts in self.t_stage]
        y0 = [float(v) for v in self.launch]
        for i, v in zip(self.free, p_launch):
            y0[i] = float(v)
        x, z, vx, vz = y0
        # the kernel evaluates the system's own tables (exact), in either units
        Y, V = backend.run(self.system, lambda: self._run_compiled(th, x, z, vx, vz),
                           lambda: self._run_python(th, x, z, vx, vz), units=backend.ANY_UNITS, exact=True)
        return self._sensitivities(pitch, th, Y, V, sens)

    def _run_compiled(self, th, x, z, vx, vz):
        """The RK4 loop in C (:func:`glidecore.kernels.drive_rk4`) on the system's exact tables, or None when the
        kernel declines (then the Python loop runs, with the same results bit for bit)."""
        return kernels.drive_rk4(self.system.coefficients, self.system.units == "rescaled", self.system.k,
                                 self.system.g, self.h, th[0], th[1], th[2], (x, z, vx, vz))

    def _run_python(self, th, x, z, vx, vz):
        """The RK4 loop on Python floats (what the compiled kernel does, operation for operation)."""
        th1, th2, th3 = (a.tolist() for a in th)
        acc = self.system.accelerations
        hs = self.h.tolist()
        K = len(hs)
        Y = np.empty((K + 1, 4))
        Y[0] = (x, z, vx, vz)
        V = np.empty((4, 2, K))  # stage velocities, for the linearisation
        for k in range(K):
            h = hs[k]
            h2 = 0.5 * h
            a1x, a1z = acc(vx, vz, th1[k], "hold")
            v2x, v2z = vx + h2 * a1x, vz + h2 * a1z
            a2x, a2z = acc(v2x, v2z, th2[k], "hold")
            v3x, v3z = vx + h2 * a2x, vz + h2 * a2z
            a3x, a3z = acc(v3x, v3z, th2[k], "hold")
            v4x, v4z = vx + h * a3x, vz + h * a3z
            a4x, a4z = acc(v4x, v4z, th3[k], "hold")
            V[0, 0, k], V[0, 1, k], V[1, 0, k], V[1, 1, k] = vx, vz, v2x, v2z
            V[2, 0, k], V[2, 1, k], V[3, 0, k], V[3, 1, k] = v3x, v3z, v4x, v4z
            h6 = h / 6.0
            x += h6 * (vx + 2 * v2x + 2 * v3x + v4x)
            z += h6 * (vz + 2 * v2z + 2 * v3z + v4z)
            vx += h6 * (a1x + 2 * a2x + 2 * a3x + a4x)
            vz += h6 * (a1z + 2 * a2z + 2 * a3z + a4z)
            Y[k + 1] = (x, z, vx, vz)
        return Y, V

    def _sensitivities(self, pitch, th, Y, V, sens):
        """The states at the samples and, with ``sens``, their derivatives: S_{k+1} = Phi_k S_k + Gamma_k."""
        K = self.h.size
        if not (np.all(np.isfinite(Y))):
            raise ParameterError("the glide could not be integrated (the state is no longer finite)")
        states = Y[self.samples]
        nl = len(self.free)
        P = pitch.n + nl
        if not sens or P == 0:
            return states, None
        lin = self.system.linearization
        stage_pitch = (th[0], th[1], th[1], th[2])
        A, b = [], []
        for s in range(4):
            _, J, fth = lin(V[s, 0], V[s, 1], stage_pitch[s], outside="hold")
            As = np.zeros((K, 4, 4))
            As[:, 0, 2] = As[:, 1, 3] = 1.0
            As[:, 2:, 2:] = np.moveaxis(J, -1, 0)
            bs = np.zeros((K, 4))
            bs[:, 2:] = fth.T
            A.append(As)
            b.append(bs)
        Bm = [pitch.basis(ts) for ts in self.t_stage]
        Bs = (Bm[0], Bm[1], Bm[1], Bm[2])
        hk = self.h[:, None, None]
        eye = np.eye(4)[None]
        M1 = A[0]
        M2 = A[1] @ (eye + 0.5 * hk * M1)
        M3 = A[2] @ (eye + 0.5 * hk * M2)
        M4 = A[3] @ (eye + hk * M3)
        Phi = eye + hk / 6.0 * (M1 + 2 * M2 + 2 * M3 + M4)
        n_p = pitch.n
        Gam = np.zeros((K, 4, P))
        if n_p:
            G1 = b[0][:, :, None] * Bs[0][:, None, :]
            G2 = 0.5 * hk * (A[1] @ G1) + b[1][:, :, None] * Bs[1][:, None, :]
            G3 = 0.5 * hk * (A[2] @ G2) + b[2][:, :, None] * Bs[2][:, None, :]
            G4 = hk * (A[3] @ G3) + b[3][:, :, None] * Bs[3][:, None, :]
            Gam[:, :, :n_p] = hk / 6.0 * (G1 + 2 * G2 + 2 * G3 + G4)
        S = np.zeros((4, P))
        for j, i in enumerate(self.free):
            S[i, n_p + j] = 1.0
        out = np.empty((K + 1, 4, P))
        out[0] = S
        for k in range(K):
            S = Phi[k] @ S + Gam[k]
            out[k + 1] = S
        return states, out[self.samples]
