"""``stchaos systems``: list the built-in systems."""

import json


def register(sub):
    p = sub.add_parser("systems", help="list the built-in systems")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from stchaos.models.systems import SYSTEMS

    if args.json:
        print(json.dumps({name: {"description": s.description, "kind": s.kind,
                                 "parameters": s.defaults(), "schemes": list(s.schemes)}
                          for name, s in SYSTEMS.items()}))
        return 0
    for name, spec in SYSTEMS.items():
        params = ", ".join(f"{p.name}={p.default}" for p in spec.params)
        print(f"{name:10s} {spec.description}\n{'':10s} parameters: {params}; schemes: {', '.join(spec.schemes)}")
    return 0
