"""``stchaos systems``: list the built-in systems, their parameters and default numerics."""

import json


def register(sub):
    p = sub.add_parser("systems", help="list the built-in systems, their parameters and default numerics")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def default_numerics(spec) -> dict:
    """The numerics a run of ``spec`` at its default parameters uses where neither caller nor scene sets them.

    ``exponents`` is the number of leading exponents (the whole tangent space
    unless the system's default asks for fewer); ``qr_time`` the QR interval
    as a time (a run rounds it to whole steps of ``dt``).
    """
    from dataclasses import asdict

    num = asdict(spec.numerics)
    tdim = spec.build().kernels.tangent_dim
    num["exponents"] = tdim if num["exponents"] is None else min(num["exponents"], tdim)
    return num


def run(args) -> int:
    from stchaos.models.systems import SYSTEMS

    numerics = {name: default_numerics(s) for name, s in SYSTEMS.items()}
    if args.json:
        print(json.dumps({name: {"description": s.description, "kind": s.kind,
                                 "parameters": s.defaults(), "schemes": list(s.schemes), "numerics": numerics[name]}
                          for name, s in SYSTEMS.items()}))
        return 0
    for name, spec in SYSTEMS.items():
        params = ", ".join(f"{p.name}={p.default}" for p in spec.params)
        num = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in numerics[name].items())
        print(f"{name:10s} {spec.description}\n{'':10s} parameters: {params}; schemes: {', '.join(spec.schemes)}"
              f"\n{'':10s} default numerics: {num}")
    return 0
