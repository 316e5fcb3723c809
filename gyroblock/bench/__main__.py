"""Run every benchmark: ``python -m gyroblock.bench [design simulate robust riccati estimation onboard]``."""

import importlib
import sys

BENCHES = ("design", "simulate", "robust", "riccati", "estimation", "onboard")


def main(argv: list[str] | None = None) -> int:
    names = (argv if argv is not None else sys.argv[1:]) or list(BENCHES)
    for name in names:
        try:
            mod = importlib.import_module(f"gyroblock.bench.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"gyroblock.bench.{name}":
                print(f"[bench {name}: not available]")
                continue
            raise
        print(f"== bench {name} ==", flush=True)
        mod.main()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
