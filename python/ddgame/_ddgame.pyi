"""Type stubs of ddgame._ddgame, the Rust extension under the Python API (python/src/*.rs).

Use the Python API (:class:`ddgame.Problem`, :func:`ddgame.load`); these classes are its engine
room. Every method that computes runs with the interpreter's lock released and raises
``ddgame.InputError`` or ``ddgame.NumericalError`` with the command line's messages.
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
_Options = Optional[Dict[str, Any]]

class Game:
    """A validated game with its offline data in numpy arrays (float64, column-major: read in
    place when given so, copied once into that layout otherwise)."""

    @staticmethod
    def build(
        t_ini: int,
        players: Sequence[Any],
        data: Sequence[Union[Tuple[npt.ArrayLike, npt.ArrayLike], Dict[str, npt.ArrayLike]]],
        initial: Union[Tuple[npt.ArrayLike, npt.ArrayLike], Dict[str, npt.ArrayLike]],
        system: Optional[Dict[str, Any]] = None,
    ) -> Game:
        """Validates a game from its parts (the problem file's fields); a broken rule raises
        ``ddgame.InputError`` naming the field."""

    @staticmethod
    def load(path: _Path) -> Game:
        """Reads and validates a problem file."""

    @staticmethod
    def from_json(text: str, base_dir: Optional[_Path] = None) -> Game:
        """Parses and validates the JSON text of a problem file."""

    @staticmethod
    def simulate_file(path: _Path, options: _Options = None) -> Game:
        """``ddgame simulate FILE`` on a file that need not hold data yet."""

    def check(self, options: _Options = None) -> Document:
        """``ddgame check``."""

    def solve(self, options: _Options = None) -> Document:
        """``ddgame solve`` (options need ``horizon``)."""

    def known(self, options: _Options = None) -> Document:
        """``ddgame known`` (``horizon`` or ``infinite``)."""

    def sweep(self, options: _Options = None) -> Document:
        """``ddgame sweep`` (options need ``t_max``)."""

    def play(self, options: _Options = None) -> Document:
        """``ddgame play`` (options need ``horizons``)."""

    def verify(self, options: _Options = None) -> Document:
        """``ddgame verify`` (options: ``horizon``, ``receding``, ``profile``, …)."""

    def report(self, options: _Options = None) -> Document:
        """``ddgame report``'s check and sweep."""

    def simulate(self, options: _Options = None) -> Game:
        """``ddgame simulate`` on this game's system (options need ``lengths``)."""

    def to_json(self) -> str:
        """The problem file as JSON text."""

    def to_dict(self) -> Dict[str, Any]:
        """The problem file as Python objects."""

    @property
    def t_ini(self) -> int:
        """T_ini."""

    @property
    def n_players(self) -> int:
        """N."""

    @property
    def m(self) -> int:
        """m = Σ m_i."""

    @property
    def p(self) -> int:
        """p."""

    @property
    def players(self) -> List[Dict[str, Any]]:
        """The players as dicts."""

    @property
    def data(self) -> List[Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
        """The arrays the engine reads, (u, y) per trajectory."""

    @property
    def initial(self) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(u_ini, y_ini)."""

    @property
    def system(self) -> Optional[Dict[str, Any]]:
        """The known system, or None."""

    def data_pointers(self) -> List[Tuple[int, int]]:
        """The address each trajectory's u and y signals read from (0 when empty)."""

    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]: ...

class Document:
    """One command's result: ``to_dict()`` is the command line's JSON document."""

    @property
    def kind(self) -> str:
        """The command: ``check``, ``solve``, ``known``, ``known-infinite``, ``sweep``, ``play``,
        ``report``."""

    def to_dict(self) -> Dict[str, Any]:
        """The document as Python objects (non-finite numbers as None)."""

    def to_json(self) -> str:
        """The command line's JSON text, byte for byte."""

    def singular_values(self) -> Optional[List[npt.NDArray[np.float64]]]:
        """The singular values of every probed H_L (check and report)."""

    @staticmethod
    def _from_bytes(kind: str, data: bytes) -> Document: ...
    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]: ...

def _panic_for_test() -> None:
    """Panics inside the engine guard: raises ``ddgame.Error``."""
