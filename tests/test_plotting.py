"""Figures (geardyn.plotting): returned as Figure objects, drawn into a given axes, no pyplot state."""

import matplotlib.pyplot as plt
from matplotlib.figure import Figure


def test_plots_return_figures_and_leave_pyplot_alone(paper):
    before = plt.get_fignums()
    k = paper.stage(1).mesh_stiffness(slices=8, positions=16)
    fig = k.plot()
    assert isinstance(fig, Figure) and fig.axes[0].get_xlabel() == "time [ms]"
    # drawn into a caller's axes: the same figure comes back, with one line added
    own = Figure()
    ax = own.subplots()
    assert k.plot(ax=ax) is own and len(ax.lines) == 1
    assert plt.get_fignums() == before                   # nothing registered with pyplot
