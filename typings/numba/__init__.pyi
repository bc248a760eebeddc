# Stubs for the part of numba spikenav uses (numba ships no type information).
# `njit` keeps the decorated function's own signature, so a kernel is type-checked as the
# Python function it is; numba checks the compiled types itself when it compiles.
from collections.abc import Callable
from typing import Any, TypeVar, overload

_F = TypeVar("_F", bound=Callable[..., Any])

__version__: str

@overload
def njit(func: _F, /) -> _F: ...
@overload
def njit(*args: Any, **kwargs: Any) -> Callable[[_F], _F]: ...

prange = range

def typeof(value: object) -> Any: ...
def __getattr__(name: str) -> Any: ...
