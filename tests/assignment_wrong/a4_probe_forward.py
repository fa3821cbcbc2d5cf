"""a4 · the second-tick probe always moves forward at full speed (v = 1), whatever the target.

Grasping then looks harmful when the target lies behind the hand, and the run settles
one probe step (0.1) short of targets ahead.
"""

EXPECTED_SCORE = 7

# %% solution
def build_network(horizon=2):
    net = Network()
    net.action("v", (), nominal=lambda known: jnp.asarray(1.0))
    net.action("close", ())
    net.sensed("target", ())
    net.component("grip", lambda grip, close: grip + CLOSE_RATE * close * (1.0 - grip),
                  inputs=(prev("grip"), "close"), shape=())
    net.component("hand", lambda hand, v: hand + DT * v, inputs=(prev("hand"), "v"), shape=())
    net.connection("carried", lambda grip, hand, obj: grip * near(hand, obj),
                   inputs=("grip", prev("hand"), prev("obj")), shape=(), regime=("grip",))
    net.component("obj", lambda obj, hand, carried: obj + carried * (hand - obj),
                  inputs=(prev("obj"), "hand", "carried"), shape=())
    net.goal("g", lambda obj, target: (obj - target) ** 2, inputs=("obj", "target"))
    return net.build(horizon=horizon)
