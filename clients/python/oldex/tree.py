"""Tree: a read-only view of an ITI tree, as a notebook shows it."""

import json
import shutil
import subprocess


class Tree:
    """One tree: its nodes, tests and class counts, and renderings.

    ``nodes`` is a list of dicts in the tree's own order (node 0 is the root), each with
    ``index``, ``leaf``, ``label``, ``counts`` (per class, in ``classes`` order) and, for a
    decision node, ``attribute``, ``cut`` (numeric) or ``symbol`` (symbolic), ``test`` (as
    people read it), ``merit``, ``left`` (where the test holds), ``right`` and ``pruned``.
    """

    def __init__(self, core_tree):
        self._tree = core_tree

    @property
    def nodes(self):
        return self._tree.nodes()

    @property
    def classes(self):
        return list(self._tree.classes)

    @property
    def attributes(self):
        return list(self._tree.attributes)

    @property
    def num_tests(self):
        return self._tree.num_tests

    @property
    def num_leaves(self):
        return self._tree.num_leaves

    @property
    def depth(self):
        return self._tree.depth

    def pruned(self):
        """The virtually pruned view (MDL, docs/iti.md#virtual-pruning): the same tree with
        the nodes that answer as leaves marked ``pruned``; it classifies as the pruned tree."""
        return Tree(self._tree.pruned())

    def tested_attributes(self):
        """The attributes tested by decision nodes, each once, sorted."""
        return sorted({n["attribute"] for n in self.nodes if not n["leaf"]})

    def to_text(self):
        """ITI's preorder text format (docs/tree_text_format.md), the legend first."""
        return self._tree.to_text()

    def to_json(self, indent=2):
        """Nested JSON with class names, tests and counts, as ``oldexctl iti --format json``."""
        return self._tree.to_json(indent)

    def to_dict(self):
        return json.loads(self._tree.to_json(-1))

    def to_dot(self, title=""):
        """Graphviz DOT."""
        return self._tree.to_dot(title)

    def to_svg(self, title=""):
        """SVG drawn by Graphviz's ``dot`` (RuntimeError when it is not installed)."""
        dot = shutil.which("dot")
        if dot is None:
            raise RuntimeError("drawing a tree needs Graphviz's 'dot' (apt-get install graphviz)")
        done = subprocess.run([dot, "-Tsvg"], input=self.to_dot(title).encode(),
                              capture_output=True, check=False)
        if done.returncode != 0:
            raise RuntimeError(f"dot failed: {done.stderr.decode(errors='replace').strip()}")
        return done.stdout.decode()

    def _repr_svg_(self):
        return self.to_svg() if shutil.which("dot") else None

    def __repr__(self):
        return (f"<oldex.Tree: {self.num_tests} tests, {self.num_leaves} leaves, "
                f"depth {self.depth}, classes {self.classes}>")

    def __eq__(self, other):
        return isinstance(other, Tree) and self.to_json(-1) == other.to_json(-1)

    def __hash__(self):
        return hash(self.to_json(-1))
