"""Entry points and benchmarks. Importing the package registers the resolvers that name run
folders (:mod:`experiments.io`)."""

from experiments import io as _io  # noqa: F401
