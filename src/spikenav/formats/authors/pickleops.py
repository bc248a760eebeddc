"""The pickle opcodes :mod:`spikenav.formats.authors.plainpickle` executes, by what they build.

Plain data of protocols 0-4 only: objects, persistent ids, the extension registry,
out-of-band buffers and bytearray have no opcode here, so the interpreter refuses them.
"""

from __future__ import annotations

INT_OPCODES = frozenset({"INT", "BININT", "BININT1", "BININT2", "LONG", "LONG1"})
FLOAT_OPCODES = frozenset({"FLOAT", "BINFLOAT"})
STRING_OPCODES = frozenset(
    {
        "STRING",
        "BINSTRING",
        "SHORT_BINSTRING",
        "UNICODE",
        "BINUNICODE",
        "SHORT_BINUNICODE",
        "BINBYTES",
        "SHORT_BINBYTES",
    }
)
#: Opcodes that push one literal (number, string or bytes): the bulk of a network pickle.
LITERAL_OPCODES = INT_OPCODES | FLOAT_OPCODES | STRING_OPCODES
#: Every opcode the interpreter executes.
DATA_OPCODES = LITERAL_OPCODES | frozenset(
    {
        "PROTO",
        "FRAME",
        "STOP",
        "MARK",
        "POP",
        "POP_MARK",
        "DUP",
        "NONE",
        "NEWTRUE",
        "NEWFALSE",
        "EMPTY_LIST",
        "APPEND",
        "APPENDS",
        "LIST",
        "EMPTY_TUPLE",
        "TUPLE",
        "TUPLE1",
        "TUPLE2",
        "TUPLE3",
        "EMPTY_DICT",
        "DICT",
        "SETITEM",
        "SETITEMS",
        "PUT",
        "BINPUT",
        "LONG_BINPUT",
        "GET",
        "BINGET",
        "LONG_BINGET",
        "MEMOIZE",
        "GLOBAL",
        "STACK_GLOBAL",
        "REDUCE",
        "BUILD",
    }
)
