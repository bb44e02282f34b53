"""Named Fast Downward and SymK search configurations, as plain data."""

from __future__ import annotations

from dataclasses import dataclass

from pickplan.encodings.sas import SasTask
from pickplan.errors import InputError


@dataclass(frozen=True)
class SearchConfig:
    """One planner process: which engine (both reached as unified-planning engines) and which search."""

    name: str
    engine: str  # "fast-downward" (up-fast-downward) or "symk" (up-symk: symbolic search on Fast Downward)
    search: str | None = None
    alias: str | None = None
    proves_optimal: bool = False  # optimal search (admissible A* or symbolic uniform-cost) on a unit-cost task
    iterated: bool = False  # reports ever better plans (plan files .1, .2, ...) until it stops
    # SymK's preprocessor first: it orders the variables along the causal graph (the order
    # SymK's own BDD variable ordering starts from) and, on tasks without axioms, adds h2
    # mutexes for the backward search and drops operators h2 proves useless.
    preprocess: bool = False
    # The form of pickplan's own grounding it reads on the sas route (pickplan.encodings.sas.joint_sas):
    # "axioms" for searches that handle derived variables well, "areas" or "flags" for the rest
    # (flags: several times cheaper set-up, 10-20% slower expansions: for the many short searches
    # of allocation-fd; docs/performance.md, "Collision forms of the SAS task").
    sas_collisions: str = "axioms"

    @property
    def label(self) -> str:
        search = (self.search or "--alias " + self.alias).replace(ARM_PDBS, "max over per-arm pattern databases")
        return f"{self.engine}: {'preprocessor, ' if self.preprocess else ''}{search}"

    def search_options(self, sas: SasTask | None = None) -> str | None:
        """The search string for this task: "{arm_pdbs}" stands for the maximum over the task's
        per-arm pattern databases (SasTask.arm_patterns), blind() where it has none (or where
        the task is not pickplan's grounding: the variable numbers are its own)."""
        if self.search is None or ARM_PDBS not in self.search:
            return self.search
        pdbs = [f"pdb(pattern=manual_pattern([{','.join(map(str, p))}]))" for p in (sas.arm_patterns if sas else ())]
        heuristic = "blind()" if not pdbs else pdbs[0] if len(pdbs) == 1 else f"max([{','.join(pdbs)}])"
        return self.search.replace(ARM_PDBS, heuristic)


ARM_PDBS = "{arm_pdbs}"


# Named configurations, as --engine reaches them ("fd:NAME" or "symk:NAME"; several, comma-separated,
# run side by side). Every one of them is an optimal search or a well-known satisficing one; the
# registry's choices (pickplan.planners.registry) are documented in docs/planners.md.
CONFIGS = {
    c.name: c
    for c in (
        # symbolic bidirectional uniform-cost search: optimal's proof beyond two arms
        SearchConfig("symk:bd", "symk", search="sym_bd(silent=true)", proves_optimal=True),
        # the same from the preprocessor's variable order: SymK's time on one task swings 3x with
        # the order its BDD ordering starts from, so optimal runs both side by side
        SearchConfig("symk:bd-pre", "symk", search="sym_bd(silent=true)", proves_optimal=True, preprocess=True),
        SearchConfig("symk:fw", "symk", search="sym_fw(silent=true)", proves_optimal=True),
        # blind A*: no set-up cost, the quickest proof on very small tasks
        SearchConfig("fd:blind", "fast-downward", sas_collisions="areas", search="astar(blind())", proves_optimal=True),
        # A* on the maximum of per-arm pattern databases (each arm's remaining work alone, exact
        # where one arm's parts are its own): the per-allocation proofs of allocation-fd
        SearchConfig(
            "fd:arm-pdbs", "fast-downward", sas_collisions="flags", search=f"astar({ARM_PDBS})", proves_optimal=True
        ),
        SearchConfig(
            "fd:ipdb", "fast-downward", sas_collisions="areas", search="astar(ipdb(max_time=10))", proves_optimal=True
        ),
        SearchConfig("fd:lmcut", "fast-downward", sas_collisions="areas", search="astar(lmcut())", proves_optimal=True),
        SearchConfig(
            "fd:ms",
            "fast-downward",
            proves_optimal=True,
            sas_collisions="areas",
            search=(
                "astar(merge_and_shrink(shrink_strategy=shrink_bisimulation(greedy=false),"
                "merge_strategy=merge_sccs(order_of_sccs=topological,merge_selector=score_based_filtering("
                "scoring_functions=[goal_relevance(),dfp(),total_order()])),"
                "label_reduction=exact(before_shrinking=true,before_merging=false),max_states=50000,"
                "threshold_before_merge=1))"
            ),
        ),
        # LAMA's first plan: fast's fallback beyond two arms
        SearchConfig("fd:lama-first", "fast-downward", alias="lama-first"),
        # LAMA iterated (ever better plans): anytime's plans beyond two arms
        SearchConfig("fd:lama", "fast-downward", alias="seq-sat-lama-2011", iterated=True),
        SearchConfig("fd:gbfs-ff", "fast-downward", search="let(h,ff(),eager_greedy([h],preferred=[h]))"),
        SearchConfig("fd:wastar2-ff", "fast-downward", search="let(h,ff(),eager_wastar([h],preferred=[h],w=2))"),
    )
}


def portfolio_configs(spec: str) -> list[SearchConfig]:
    """The configurations of an --engine portfolio, "fd:lama,symk:bd": one or more CONFIGS names."""
    names = [n.strip() for n in spec.split(",")]
    unknown = [n for n in names if n not in CONFIGS]
    if unknown or not names:
        raise InputError(
            f"--engine: unknown configuration '{unknown[0] if unknown else spec}' (known: {', '.join(CONFIGS)})"
        )
    if len(set(names)) != len(names):
        raise InputError(f"--engine: '{spec}' names a configuration twice")
    return [CONFIGS[n] for n in names]
