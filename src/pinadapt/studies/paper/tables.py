"""Tables 1-5 of Ohri & Dewan (2009) as printed, as data only (the guide's Theory page
says how to read them).
"""

from __future__ import annotations

#: Gravity [m/s^2] of the paper, the same as Pinocchio's default.
GRAVITY = 9.81

#: Table 1, nominal parameters: masses [kg], lengths [m], inertias about the COM [kg m^2].
TABLE1 = {
    "m1": 10.0,
    "m2": 5.0,
    "l1": 1.0,
    "l2": 1.0,
    "lc1": 0.5,
    "lc2": 0.5,
    "I1": 0.833,
    "I2": 0.416,
}

#: Table 2 as printed (rounded); :func:`six_parameters` computes them from Table 1.
TABLE2_PRINTED = (8.33, 1.67, 2.5, 5.0, 5.0, 2.5)

#: Table 3, the true friction: viscous Fv [N m s/rad] and Coulomb Fc [N m] per joint.
TABLE3_VISCOUS = (11.0, 1.0)
TABLE3_COULOMB = (5.0, 1.0)

#: Table 4, the initial friction estimate [Fv11, Fv22, Fc11, Fc22].
TABLE4 = (0.0, 0.0, 0.0, 0.0)

#: Table 5 as printed, (joint 1, joint 2). The paper gives no RMS.
TABLE5 = {
    "exponential": {
        "max_abs_error": [0.0202, 0.0057],
        "error_norm_sampled": [0.5717, 0.2156],
        "effort_norm_sampled": [1.2053e4, 3.7087e3],
    },
    "slotine-li": {
        "max_abs_error": [0.0976, 0.0346],
        "error_norm_sampled": [4.1794, 1.4124],
        "effort_norm_sampled": [3.6566e4, 1.2609e4],
    },
}
