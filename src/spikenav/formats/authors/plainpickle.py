"""A pickle interpreter that can build plain data and nothing else (for the authors' networks).

:func:`safe_load_pickle` never calls :mod:`pickle`. :func:`pickletools.genops` only parses the
opcode stream; the stack machine below executes the opcodes of plain data (lists, tuples,
dicts, numbers, strings, bytes) and refuses every other one. numpy's ``scalar`` and ``dtype``
are known only by name and never called: dtypes come from a fixed table built here, may only
receive the exact state numpy writes for them, and scalars are rebuilt as Python numbers from
raw bytes of the dtype's size. Objects built are counted against a budget proportional to the
input's size (:data:`~spikenav.core.limits.MAX_PICKLE_ALLOC_FACTOR`).
"""

from __future__ import annotations

import pickletools

import numpy as np

from spikenav._util.text import one_line
from spikenav.core.errors import LegacyFormatError
from spikenav.core.limits import MAX_PICKLE_ALLOC_FACTOR
from spikenav.formats.authors.pickleops import DATA_OPCODES as _DATA_OPCODES
from spikenav.formats.authors.pickleops import FLOAT_OPCODES as _FLOATS
from spikenav.formats.authors.pickleops import INT_OPCODES as _INTS
from spikenav.formats.authors.pickleops import LITERAL_OPCODES as _LITERALS

#: numpy's scalar reconstructor under both of its module names (numpy 1.x and 2.x pickles).
_SCALAR_GLOBALS = frozenset({("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar")})
_DTYPE_GLOBALS = frozenset({("numpy", "dtype")})
#: The only dtypes a pickle may name, built here (never from the pickle's state).
_DTYPES = {
    code: np.dtype(spec)
    for code, spec in {
        "f8": "<f8",
        "f4": "<f4",
        "i8": "<i8",
        "i4": "<i4",
        "b1": "?",
        "float64": "<f8",
        "float32": "<f4",
        "int64": "<i8",
        "int32": "<i4",
        "bool": "?",
    }.items()
}

#: Largest integer a network pickle may hold (int64): ids, sizes and counts beyond are nonsense.
_INT_LIMIT = 2**63


class _Callable:
    """A constructor the interpreter implements itself (the pickle names it, we decide what it does)."""

    def __init__(self, name: str):
        self.name = name


class _DType:
    """A dtype as the pickle names it: one of :data:`_DTYPES`, whose state may only be numpy's own."""

    def __init__(self, dtype: np.dtype):
        self.dtype = dtype
        self.state_checked = False


_SCALAR, _DTYPE = _Callable("numpy scalar"), _Callable("numpy.dtype")


class _Tainted(tuple):
    """A tuple holding a global or dtype: fine as REDUCE arguments, never as data."""


def _internal(o) -> bool:
    return isinstance(o, (_Callable, _DType, _Tainted))


def _cost(obj) -> int:
    """Bytes of Python object an opcode result takes (CPython 3.11 sizes): the allocation budget."""
    if isinstance(obj, str):
        return 49 + len(obj)
    if isinstance(obj, bytes):
        return 33 + len(obj)
    if isinstance(obj, list):
        return 88 + 8 * len(obj)
    if isinstance(obj, dict):
        return 224
    if isinstance(obj, tuple):
        return 40 + 8 * len(obj)
    return 32


def _plain_items(items) -> list:
    for o in items:
        if _internal(o):
            raise LegacyFormatError("refusing a pickle that puts a numpy global or dtype into its data")
    return items


def _reduce(func, args):
    if not isinstance(args, tuple):
        raise LegacyFormatError("REDUCE arguments are not a tuple")
    if func is _DTYPE:
        if (
            not (1 <= len(args) <= 3)
            or not isinstance(args[0], str)
            or args[0] not in _DTYPES
            or not all(isinstance(a, bool) for a in args[1:])
        ):
            raise LegacyFormatError(f"refusing numpy.dtype{args!r}: only {', '.join(sorted(set(_DTYPES)))}")
        return _DType(_DTYPES[args[0]])
    if func is _SCALAR:
        if len(args) != 2 or not isinstance(args[0], _DType) or not isinstance(args[1], bytes):
            raise LegacyFormatError("refusing a numpy scalar that is not (dtype, raw bytes)")
        dtype = args[0].dtype
        if len(args[1]) != dtype.itemsize:
            raise LegacyFormatError(f"a numpy {dtype} scalar needs {dtype.itemsize} bytes, got {len(args[1])}")
        return np.frombuffer(args[1], dtype=dtype)[0].item()  # a plain Python number from validated bytes
    raise LegacyFormatError("refusing to call anything but numpy's scalar and dtype reconstructors")


def _build(obj, state):
    """BUILD is only accepted on a dtype, with exactly the state numpy itself writes for it."""
    if not isinstance(obj, _DType) or obj.state_checked:
        raise LegacyFormatError("refusing to set the state of an object (BUILD)")
    if state != obj.dtype.__reduce__()[2]:
        raise LegacyFormatError(f"refusing a numpy.dtype state {state!r} (only numpy's own for {obj.dtype})")
    obj.state_checked = True
    return obj


def safe_load_pickle(data: bytes, alloc_factor: int = MAX_PICKLE_ALLOC_FACTOR):
    """Evaluate a pickle of plain data without :mod:`pickle`: nothing in it can run or fabricate objects.

    The stream is decoded by :func:`pickletools.genops` (which only parses) and executed by a
    small stack machine here that builds lists, tuples, dicts, numbers, strings and bytes, and
    nothing else. The only globals are numpy's ``scalar`` and ``dtype``, and they are not
    called: a dtype must be one of a fixed table built here (``<f8``, ``<f4``, ``<i8``, ``<i4``,
    bool) and may only receive the exact state numpy writes for it; a scalar is rebuilt as a
    plain Python number from raw bytes of exactly that dtype's size. The objects built are
    counted against a budget of ``alloc_factor`` bytes per byte of pickle.

    Parameters
    ----------
    data : bytes
    alloc_factor : int
        Allocation budget per byte of input (:data:`~spikenav.core.limits.MAX_PICKLE_ALLOC_FACTOR`).

    Returns
    -------
    The unpickled plain data (numpy scalars as Python numbers).

    Raises
    ------
    LegacyFormatError
        A forbidden opcode, global or call, a malformed stream, or an exceeded budget.

    Examples
    --------
    >>> import os, pickle
    >>> from spikenav.formats.authors import safe_load_pickle
    >>> safe_load_pickle(pickle.dumps([1, (2.5, "a"), {3: b"x"}]))
    [1, (2.5, 'a'), {3: b'x'}]
    >>> safe_load_pickle(pickle.dumps(os.getcwd))
    Traceback (most recent call last):
    ...
    spikenav.core.errors.LegacyFormatError: refusing to unpickle global posix.getcwd: not a plain data type
    """
    vm = _Machine(alloc_factor * len(data) + (1 << 16), alloc_factor)
    try:
        for op, arg, pos in pickletools.genops(data):
            if vm.execute(op.name, arg, pos):
                return vm.result
    except LegacyFormatError:
        raise
    except (
        ValueError,
        TypeError,
        IndexError,
        KeyError,
        EOFError,
        OverflowError,
        UnicodeDecodeError,
        AttributeError,
        RecursionError,
    ) as exc:  # truncated or corrupt stream
        raise LegacyFormatError(f"not a readable network pickle ({type(exc).__name__}: {one_line(exc)})") from None
    raise LegacyFormatError("not a readable network pickle (no STOP)")


_STACK_OPS = frozenset({"PROTO", "FRAME", "MARK", "POP", "POP_MARK", "DUP", "PUT", "BINPUT", "LONG_BINPUT", "GET"})
_TUPLE_SIZES = {"TUPLE": None, "TUPLE1": 1, "TUPLE2": 2, "TUPLE3": 3}
_EMPTY = {"EMPTY_LIST": list, "EMPTY_DICT": dict, "EMPTY_TUPLE": tuple}


class _Machine:
    """The stack machine of :func:`safe_load_pickle`: stack, marks, memo and the bytes spent."""

    def __init__(self, budget: int, alloc_factor: int):
        self.budget, self.alloc_factor = budget, alloc_factor
        self.stack: list = []
        self.marks: list[int] = []
        self.memo: dict = {}
        self.spent = 0
        self.result: object = None

    def check_budget(self) -> None:
        if self.spent > self.budget:
            raise LegacyFormatError(f"refusing a pickle that builds over {self.alloc_factor}x its size in objects")

    def pop_mark(self) -> list:
        if not self.marks:
            raise LegacyFormatError("malformed pickle: no MARK")
        k = self.marks.pop()
        items = self.stack[k:]
        del self.stack[k:]
        return items

    def execute(self, name: str, arg, pos: int | None) -> bool:
        """Run one opcode; True at ``STOP`` (the value is :attr:`result`)."""
        stack = self.stack
        if name in _LITERALS:  # the bulk of a network: numbers, short strings and bytes
            if name in _INTS and not -_INT_LIMIT <= arg < _INT_LIMIT:
                raise LegacyFormatError(f"integer at byte {pos} does not fit 64 bits")
            obj = float(arg) if name in _FLOATS else arg
            self.spent += _cost(obj)
            stack.append(obj)
            return False
        if name == "MEMOIZE":
            self.memo[len(self.memo)] = stack[-1]
            self.spent += 48
            return False
        if name == "LONG_BINGET" or name == "BINGET":
            stack.append(self.memo[arg])
            return False
        if name not in _DATA_OPCODES:
            raise LegacyFormatError(f"refusing pickle opcode {name} at byte {pos}: not plain data")
        if name == "STOP":
            if len(stack) != 1 or self.marks:
                raise LegacyFormatError("malformed pickle: STOP with a stack of the wrong size")
            self.result = _plain_items(stack)[0]
            return True
        if name in _STACK_OPS:
            self._stack_op(name, arg)
        elif name in ("GLOBAL", "STACK_GLOBAL"):
            stack.append(self._global(name, arg))
        elif name in ("APPEND", "APPENDS"):
            items = [stack.pop()] if name == "APPEND" else self.pop_mark()
            if not isinstance(stack[-1], list):
                raise LegacyFormatError("malformed pickle: APPEND to a non-list")
            stack[-1].extend(_plain_items(items))
            self.spent += 12 * len(items)
        elif name in ("SETITEM", "SETITEMS"):
            items = [stack.pop(-2), stack.pop()] if name == "SETITEM" else self.pop_mark()
            if len(items) % 2:
                raise LegacyFormatError("malformed pickle: odd number of dict items")
            target = stack[-1]
            if not isinstance(target, dict):
                raise LegacyFormatError("malformed pickle: SETITEM on a non-dict")
            self._set_items(target, items)
            self.check_budget()
        else:
            obj = self._value(name)
            self.spent += _cost(obj)
            self.check_budget()
            stack.append(obj)
        return False

    def _stack_op(self, name: str, arg) -> None:
        stack = self.stack
        if name == "MARK":
            self.marks.append(len(stack))
        elif name == "POP":
            stack.pop()
        elif name == "POP_MARK":
            self.pop_mark()
        elif name == "DUP":
            stack.append(stack[-1])
            self.spent += 8
        elif name in ("PUT", "BINPUT", "LONG_BINPUT"):
            self.memo[arg] = stack[-1]
            self.spent += 48
        elif name == "GET":
            stack.append(self.memo[arg])
        # PROTO, FRAME: nothing to do

    def _global(self, name: str, arg):
        if name == "GLOBAL":
            module, _, gname = arg.partition(" ")
        else:
            gname, module = self.stack.pop(), self.stack.pop()
            if not isinstance(module, str) or not isinstance(gname, str):
                raise LegacyFormatError("malformed pickle: STACK_GLOBAL of non-strings")
        if (module, gname) in _SCALAR_GLOBALS:
            return _SCALAR
        if (module, gname) in _DTYPE_GLOBALS:
            return _DTYPE
        raise LegacyFormatError(f"refusing to unpickle global {module}.{gname}: not a plain data type")

    def _set_items(self, target: dict, items: list) -> None:
        if len(items) % 2:
            raise LegacyFormatError("malformed pickle: odd number of dict items")
        for k in range(0, len(_plain_items(items)), 2):
            target[items[k]] = items[k + 1]  # unhashable keys raise TypeError (a corrupt stream)
        self.spent += 56 * (len(items) // 2)

    def _value(self, name: str):
        """The object that a value-building opcode pushes."""
        stack = self.stack
        if name == "REDUCE":
            args = stack.pop()
            return _reduce(stack.pop(), args)
        if name == "BUILD":
            state = stack.pop()
            return _build(stack.pop(), state)
        if name == "NONE":
            return None
        if name in ("NEWTRUE", "NEWFALSE"):
            return name == "NEWTRUE"
        if name in _EMPTY:
            return _EMPTY[name]()
        if name == "LIST":
            return _plain_items(self.pop_mark())
        if name in _TUPLE_SIZES:
            n = _TUPLE_SIZES[name]
            if n is None:
                items = self.pop_mark()
            else:
                if len(stack) - (self.marks[-1] if self.marks else 0) < n:
                    raise LegacyFormatError("malformed pickle: tuple of missing items")
                items = stack[-n:]
                del stack[-n:]
            return _Tainted(items) if any(_internal(o) for o in items) else tuple(items)
        if name == "DICT":
            obj: dict = {}
            self._set_items(obj, self.pop_mark())
            return obj
        raise LegacyFormatError(f"unhandled pickle opcode {name}")  # pragma: no cover - _DATA_OPCODES are handled
