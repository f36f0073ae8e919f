#!/usr/bin/python3
"""The dependency graph follows the data flow (docs/architecture.md#dependency-rules): checks
every #include "…" of the project's C++ sources against the rooms each folder may use.

    include_rules.py REPOSITORY_ROOT

Prints each include that breaks a rule as FILE:LINE: INCLUDE (RULE) and exits 1 if there is
any; exits 0 saying how many includes it checked otherwise.
"""

import pathlib
import re
import sys

# (folder, folders it must not include from, why).  A file is checked by the rules of every
# folder it is in (server/sessions by those of server/sessions and of server), so a new room is
# checked by the rules of its parents.
RULES = [
    ("common/behavior", ["common/context", "common/iti", "common/experiments", "server", "robotd",
                         "clients"], "sequences and the catalog learn nothing"),
    ("common/stickers", ["common/", "server", "robotd", "clients"], "stickers depend on nothing"),
    ("common/sim", ["common/context", "common/iti", "common/experiments", "server", "robotd",
                    "clients"], "the virtual robot learns nothing"),
    ("common/kinematics", ["common/context", "common/iti", "common/experiments", "server",
                           "robotd", "clients"], "kinematics learn nothing"),
    ("common/iti", ["common/context", "common/experiments", "common/behavior", "server", "robotd",
                    "clients"], "ITI knows no robots, sessions or OLDEX"),
    ("common/context", ["common/experiments", "server", "robotd", "clients"],
     "OLDEX uses ITI and sequences, nothing above them"),
    ("common/", ["server", "robotd", "clients"], "common/ is below every program"),
    ("robotd", ["common/context", "common/iti", "common/experiments", "server", "clients"],
     "a robot learns nothing and talks to the server only over RobotLink"),
    ("server/store", ["server/security", "server/sessions", "server/chain", "server/services"],
     "the store is the lowest room"),
    ("server/security", ["server/sessions", "server/chain", "server/services"],
     "security is below sessions"),
    ("server/sessions", ["server/chain", "server/services"], "sessions are below the chain"),
    ("server/chain", ["server/services"], "the chain runner is below the services"),
    ("server", ["common/experiments", "robotd", "clients"],
     "the server runs no experiments and links no robot or client"),
]

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def rules_for(path):
    return [(folder, forbidden, why) for folder, forbidden, why in RULES
            if path.startswith(folder.rstrip("/") + "/")]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = pathlib.Path(sys.argv[1])
    broken, checked = [], 0
    for source in sorted(root.glob("**/*")):
        if source.suffix not in (".h", ".cc") or "build" in source.relative_to(root).parts[0]:
            continue
        rel = source.relative_to(root).as_posix()
        rules = rules_for(rel)
        if not rules:
            continue
        own = rel.rsplit("/", 1)[0] + "/"  # the file's own folder may always be included
        for number, line in enumerate(source.read_text(encoding="utf-8").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            checked += 1
            included = m.group(1)
            if included.startswith(own):
                continue
            for folder, forbidden, why in rules:
                for f in forbidden:
                    if included.startswith(f.rstrip("/") + "/"):
                        broken.append(
                            f"{rel}:{number}: {included} ({folder} may not use {f}: {why})")
    for b in broken:
        print(b)
    if broken:
        sys.exit(1)
    if checked == 0:
        sys.exit(f"no includes found under {root}: is it the repository's root?")
    print(f"{checked} includes follow the rules")


if __name__ == "__main__":
    main()
