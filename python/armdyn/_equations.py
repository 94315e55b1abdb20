"""SymPy matrices of an arm's equations of motion, from the expression graph it is compiled
from (no derivation here: the graph is armdyn's, SymPy only holds it)."""


class Equations:
    """τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇) as SymPy matrices.

    M (n × n), C, G, D, Q = M q̈ + C + G + D (n × 1), T = ½ q̇ᵀ M q̇ (a scalar), the symbols
    q, qd, qdd (n × 1 matrices), and `values`: the parameter symbols (masses m1, centres of
    mass c1x…, inertias I1xx…, damping b1…, gravity g) with their model values. The
    intermediates of the graph are substituted: each matrix entry is a closed expression.
    """

    def __init__(self, M, C, G, D, q, qd, qdd, values):
        self.M, self.C, self.G, self.D = M, C, G, D
        self.q, self.qd, self.qdd = q, qd, qdd
        self.Q = M * qdd + C + G + D
        self.T = ((qd.T * M * qd)[0, 0]) / 2
        self.values = values

    def latex(self):
        """The four matrices as LaTeX (an aligned block)."""
        import sympy as sp

        rows = [f"{name} &= {sp.latex(getattr(self, name))}" for name in ("M", "C", "G", "D")]
        return "\\begin{aligned}\n" + " \\\\\n".join(rows) + "\n\\end{aligned}"

    def numeric(self):
        """The same matrices with the parameters replaced by their values."""
        return Equations(
            *(m.subs(self.values) for m in (self.M, self.C, self.G, self.D)),
            self.q, self.qd, self.qdd, self.values,
        )

    def __repr__(self):
        return f"<armdyn.Equations: {self.M.shape[0]} coordinates, {len(self.values)} parameters>"


def build(arm):
    import sympy as sp

    script, absolute, link_damping = arm._sympy()
    names = {}
    exec(script, names)  # the script armdyn.spatial::to_sympy prints: symbols and matrices
    n = arm.dof
    q = sp.Matrix(sp.symbols(f"q1:{n + 1}"))
    qd = sp.Matrix(sp.symbols(f"qd1:{n + 1}"))
    qdd = sp.Matrix(sp.symbols(f"qdd1:{n + 1}"))
    values = {names[k] if isinstance(k, str) else k: v for k, v in names["values"].items()}
    # Every intermediate substituted: the matrices hold closed expressions.
    M, C, G, D = (names[k] for k in ("M", "C", "G", "D"))
    if link_damping is not None:
        # Damping of the links' absolute rates φ̇ = S q̇ (R = ½ Σ bᵢ φ̇ᵢ²), parameters b1…bn.
        b = sp.symbols(f"b1:{n + 1}")
        phid = [sum(qd[: i + 1]) for i in range(n)]
        dissipation = sum(b[i] * phid[i] ** 2 for i in range(n)) / 2
        D = sp.Matrix([dissipation]).jacobian(qd).T
        values.update({b[i]: link_damping[i] for i in range(n)})
    if absolute:
        # The chain's relative angles q = A θ: forces by Aᵀ, matrices by Aᵀ · A.
        a = sp.Matrix(n, n, lambda i, j: 1 if i == j else (-1 if j == i - 1 else 0))
        to_theta = {}
        for i in range(n):
            to_theta[q[i]] = q[i] - (q[i - 1] if i else 0)
            to_theta[qd[i]] = qd[i] - (qd[i - 1] if i else 0)
        sub = lambda m: m.subs(to_theta, simultaneous=True)  # noqa: E731
        M = a.T * sub(M) * a
        C, G = a.T * sub(C), a.T * sub(G)
        D = a.T * sub(D)
    return Equations(M, C, G, D, q, qd, qdd, values)
