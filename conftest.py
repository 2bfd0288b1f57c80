"""Strict nbval, exactly on Linux x86-64 and at the shown precision elsewhere (``tests/precision.py``).

On Linux x86-64 the committed bytes come out, so there nbval compares every
stored output as it is. On another architecture a stored number may differ in
its last digit; there a cell's output counts as the same when it says the
same words with every number equal to within one unit of its last shown
digit, and nbval compares as usual otherwise.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "tests"))
import precision  # noqa: E402


def _texts(output):
    if "text" in output:
        yield output, "text"
    for mime in ("text/plain", "text/html"):
        if mime in output.get("data", {}):
            yield output["data"], mime


def _lenient(compare):
    def compare_outputs(self, test, ref, skip_compare=None):
        if len(test) == len(ref):
            for t, r in zip(test, ref):
                for (td, tk), (rd, rk) in zip(_texts(t), _texts(r)):
                    a, b = "".join(td[tk]), "".join(rd[rk])
                    if tk == rk and a != b and precision.equal_at_shown_precision(self.sanitize(b), self.sanitize(a)):
                        td[tk] = rd[rk]
        return compare(self, test, ref, skip_compare)
    return compare_outputs


def pytest_configure(config):
    if config.pluginmanager.hasplugin("nbval") and not precision.exact():
        from nbval.plugin import IPyNbCell
        IPyNbCell.compare_outputs = _lenient(IPyNbCell.compare_outputs)
