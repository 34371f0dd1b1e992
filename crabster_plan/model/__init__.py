"""The physics of M(q) qdd + C(q, qd) qd + D(q, qd) + G(q) = tau, one module per term (MODEL.md)."""
