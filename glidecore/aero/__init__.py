"""The aero layer: lift and drag coefficient models and how they are made.

* :mod:`.coefficients` -- CL(alpha), CD(alpha) models (splines, constants) with their valid range;
* :mod:`.fitting` -- fit recipes: from data files to a spline model, exactly as the paper did;
* :mod:`.differentiation` and :mod:`.kinematics` -- coefficients derived from filmed glide trajectories.
"""

from .coefficients import CoefficientModel, ConstantCoefficients, SplineCoefficients, SplineFit
from .fitting import Recipe, build_model, resample_linear

__all__ = ["CoefficientModel", "ConstantCoefficients", "SplineCoefficients", "SplineFit", "Recipe",
           "build_model", "resample_linear"]
