"""Exact results of the bounty engine, pinned from the release before its split by concern.

Every figure of a short run (total-bounty curve, means, counters, each agent's wins, losses and
earnings, and a digest of the learned T, P, Pc and R tables) must stay bit for bit what it was,
for each method family in each experiment. The experiments are shortened (4000 steps) with
their schedules compressed so that removals, returns and rotations happen inside the horizon.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from evoforage.problems.bounty.experiments import make_experiment
from evoforage.problems.bounty.simulator import corner_ring, simulate

STEPS = 4000
SEED = 7
RING = corner_ring(60, 40)
#: the evolved-policy case: a tree unlike any hand-designed rule (scored kind)
TREE = "sub(div(mul(B, PC), T), mul(0.5, D))"


def short_experiment(name: str):
    """The experiment at 4000 steps, its schedule compressed to fit."""
    if name == "dynamic-agents":
        return make_experiment(name, STEPS, bin_size=400,
                               absences=((0, 1000, 2000), (0, 2500, 3500), (1, 1500, 3000)))
    if name == "dynamic-tasks":
        changes = tuple((step, i, *RING[(offset + i) % 4])
                        for step, offset in ((1000, 1), (2000, 3), (3000, 4)) for i in range(4))
        return make_experiment(name, STEPS, bin_size=400, home_changes=changes)
    return make_experiment(name, STEPS, bin_size=400)


def method_for(key: str):
    if key == "evolved":
        from evoforage.problems.bounty.problem import policy_method

        return policy_method(TREE)
    return key


def tables_digest(r) -> str:
    h = hashlib.sha256()
    for table in (r.T, r.P, r.Pc, r.R):
        h.update(np.ascontiguousarray(table, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def figures(r) -> dict:
    return {
        "series": [float(x) for x in r.series],
        "mean": r.mean_total_bounty, "last10": r.last10_total_bounty, "final": r.final_total_bounty,
        "counts": (r.completions, r.losses, r.abandons, r.decisions, r.random_decisions,
                   r.event_steps),
        "wins": [int(x) for x in r.wins], "agent_losses": [int(x) for x in r.agent_losses],
        "earned": [float(x) for x in r.earned], "tables": tables_digest(r),
    }


EXPECTED = {
    ('simple', 'static'): {
        'series': [4795.9, 6761.56, 6475.255, 6603.9875, 4689.0925, 3680.8325, 4144.945, 4867.5175, 5017.0275, 4325.7975],
        'mean': 5136.1915,
        'last10': 4325.7975,
        'final': 4460.0,
        'counts': (271, 255, 0, 530, 0, 811),
        'wins': [64, 69, 68, 70],
        'agent_losses': [67, 62, 62, 64],
        'earned': [23091.0, 23574.0, 22803.0, 23836.0],
        'tables': 'b3a40f6a31e939f7',
    },
    ('simple', 'dynamic-agents'): {
        'series': [4795.9, 6761.56, 6674.7, 7170.3875, 6908.45, 5822.4275, 6369.9725, 6427.7575, 4736.8975, 4220.5775],
        'mean': 5988.863,
        'last10': 4220.5775,
        'final': 4841.0,
        'counts': (211, 148, 0, 365, 0, 646),
        'wins': [19, 47, 73, 72],
        'agent_losses': [39, 31, 37, 41],
        'earned': [7347.0, 18507.0, 30321.0, 32021.0],
        'tables': '933b5ec975ba1c9b',
    },
    ('simple', 'dynamic-tasks'): {
        'series': [4795.9, 6761.56, 6237.2775, 5119.745, 4912.9275, 5044.31, 5113.1525, 4827.8575, 4678.625, 4236.95],
        'mean': 5172.8305,
        'last10': 4236.95,
        'final': 3737.0,
        'counts': (249, 221, 0, 472, 0, 752),
        'wins': [47, 73, 55, 74],
        'agent_losses': [64, 56, 51, 50],
        'earned': [17337.0, 27344.0, 19648.0, 26615.0],
        'tables': '60b18b03f4b2372d',
    },
    ('simple', 'unreliable'): {
        'series': [4802.6675, 6782.9325, 6414.125, 6216.46, 4935.3825, 3827.545, 3875.765, 4211.945, 4262.61, 3891.0875],
        'mean': 4922.052,
        'last10': 3891.0875,
        'final': 3954.0,
        'counts': (299, 307, 0, 612, 0, 911),
        'wins': [62, 76, 77, 81, 2, 1],
        'agent_losses': [69, 73, 60, 54, 20, 31],
        'earned': [21402.0, 23994.0, 23685.0, 25270.0, 354.0, 116.0],
        'tables': '097835c9fd6b4d90',
    },
    ('simple', 'traps'): {
        'series': [4799.005, 6613.465, 6117.7075, 6861.9075, 5040.665, 3731.1975, 4628.6275, 4967.0125, 4695.605, 4506.105],
        'mean': 5196.12975,
        'last10': 4506.105,
        'final': 4329.0,
        'counts': (263, 251, 0, 518, 0, 791),
        'wins': [56, 75, 74, 58],
        'agent_losses': [74, 56, 56, 65],
        'earned': [21299.0, 26211.0, 24953.0, 20359.0],
        'tables': '23bd956e9282e278',
    },
    ('complexp', 'static'): {
        'series': [4795.9, 6761.56, 6702.52, 6521.2025, 4473.0525, 3627.21, 4187.0525, 4627.2525, 4743.415, 4319.2225],
        'mean': 5075.83875,
        'last10': 4319.2225,
        'final': 4484.0,
        'counts': (277, 230, 0, 511, 0, 826),
        'wins': [64, 73, 64, 76],
        'agent_losses': [55, 59, 65, 51],
        'earned': [22435.0, 24142.0, 21224.0, 25170.0],
        'tables': '6e1055ba923eddad',
    },
    ('complexp', 'dynamic-agents'): {
        'series': [4795.9, 6761.56, 6860.145, 7416.7425, 7944.375, 6200.0975, 5911.0025, 6488.17, 5259.8775, 4192.6925],
        'mean': 6183.05625,
        'last10': 4192.6925,
        'final': 4027.0,
        'counts': (205, 148, 0, 360, 0, 616),
        'wins': [28, 42, 63, 72],
        'agent_losses': [30, 33, 44, 41],
        'earned': [10823.0, 17301.0, 28598.0, 31549.0],
        'tables': 'e6f6387759410154',
    },
    ('complexp', 'dynamic-tasks'): {
        'series': [4795.9, 6761.56, 6345.4175, 5234.94, 5003.0675, 4996.4425, 5483.5925, 4734.18, 4522.615, 4231.1275],
        'mean': 5210.88425,
        'last10': 4231.1275,
        'final': 4094.0,
        'counts': (248, 199, 0, 451, 0, 752),
        'wins': [50, 70, 54, 74],
        'agent_losses': [52, 55, 51, 41],
        'earned': [18540.0, 25981.0, 18534.0, 27143.0],
        'tables': 'ad53564a97df8366',
    },
    ('complexp', 'unreliable'): {
        'series': [4802.6675, 6782.9325, 6627.44, 5892.685, 4701.465, 3668.0175, 3923.37, 4519.7225, 4628.8025, 4196.865],
        'mean': 4974.39675,
        'last10': 4196.865,
        'final': 3639.0,
        'counts': (286, 270, 0, 562, 0, 859),
        'wins': [75, 61, 70, 76, 1, 3],
        'agent_losses': [52, 58, 55, 57, 24, 24],
        'earned': [25563.0, 20621.0, 22287.0, 24754.0, 186.0, 540.0],
        'tables': 'ceca991f38959b0c',
    },
    ('complexp', 'traps'): {
        'series': [4799.005, 6613.465, 6293.93, 6966.835, 4887.89, 4080.79, 3948.3525, 4225.5475, 4534.4775, 4379.01],
        'mean': 5072.93025,
        'last10': 4379.01,
        'final': 4007.0,
        'counts': (274, 224, 0, 501, 0, 820),
        'wins': [66, 76, 61, 71],
        'agent_losses': [57, 62, 54, 51],
        'earned': [23053.0, 25165.0, 19985.0, 24754.0],
        'tables': 'dabacf96a5bd637c',
    },
    ('simpler', 'static'): {
        'series': [4622.1925, 6068.9575, 5776.4625, 5415.6075, 4543.2125, 3981.6875, 4539.315, 4280.225, 4196.37, 4332.7475],
        'mean': 4775.67775,
        'last10': 4332.7475,
        'final': 4349.0,
        'counts': (302, 198, 0, 504, 50, 895),
        'wins': [69, 86, 74, 73],
        'agent_losses': [56, 42, 51, 49],
        'earned': [20617.0, 26891.0, 22767.0, 24044.0],
        'tables': 'f4e3b9da5f25cf1c',
    },
    ('simpler', 'dynamic-agents'): {
        'series': [4622.1925, 6068.9575, 5881.09, 6455.515, 6500.92, 5672.035, 6212.0725, 6197.895, 5066.12, 3737.895],
        'mean': 5641.46925,
        'last10': 3737.895,
        'final': 3834.0,
        'counts': (245, 125, 0, 377, 32, 711),
        'wins': [31, 52, 85, 77],
        'agent_losses': [26, 28, 32, 39],
        'earned': [10697.0, 18926.0, 31139.0, 30486.0],
        'tables': 'c426cea72b501dac',
    },
    ('simpler', 'dynamic-tasks'): {
        'series': [4622.1925, 6068.9575, 5427.685, 4763.24, 4517.1625, 5296.8625, 5001.135, 5125.97, 5214.1475, 4631.165],
        'mean': 5066.85175,
        'last10': 4631.165,
        'final': 5073.0,
        'counts': (257, 178, 0, 439, 33, 762),
        'wins': [64, 75, 52, 66],
        'agent_losses': [42, 42, 48, 46],
        'earned': [21036.0, 26787.0, 17532.0, 23742.0],
        'tables': '9f82727df56e2295',
    },
    ('simpler', 'unreliable'): {
        'series': [4615.82, 5387.3375, 5481.7975, 4851.575, 3670.9075, 4134.025, 4159.8675, 4949.9425, 4465.1025, 4381.4775],
        'mean': 4609.78525,
        'last10': 4381.4775,
        'final': 4613.0,
        'counts': (320, 246, 0, 572, 63, 950),
        'wins': [71, 93, 71, 84, 1, 0],
        'agent_losses': [54, 47, 55, 43, 21, 26],
        'earned': [22527.0, 26184.0, 21333.0, 24997.0, 128.0, 0.0],
        'tables': 'f094e16dca287ad8',
    },
    ('simpler', 'traps'): {
        'series': [4672.0, 5739.6175, 5794.58, 5267.275, 4294.9925, 4035.9, 4590.125, 4548.11, 4779.985, 4414.46],
        'mean': 4813.7045,
        'last10': 4414.46,
        'final': 4549.0,
        'counts': (294, 179, 0, 477, 54, 881),
        'wins': [69, 83, 75, 67],
        'agent_losses': [48, 40, 42, 49],
        'earned': [22152.0, 27096.0, 22676.0, 21449.0],
        'tables': 'ba55693f72659ebe',
    },
    ('exclusive', 'static'): {
        'series': [3877.0325, 4342.7, 3965.2925, 3558.605, 3953.5325, 3580.315, 3713.16, 3601.9475, 3716.38, 3676.0475],
        'mean': 3798.50125,
        'last10': 3676.0475,
        'final': 3629.0,
        'counts': (422, 0, 0, 426, 0, 1098),
        'wins': [100, 116, 98, 108],
        'agent_losses': [0, 0, 0, 0],
        'earned': [24857.0, 26640.0, 24112.0, 24914.0],
        'tables': 'd82176d893b6e4b3',
    },
    ('exclusive', 'dynamic-agents'): {
        'series': [3877.0325, 4342.7, 4178.23, 4346.4675, 6366.4425, 4316.2525, 5408.73, 5552.4075, 4477.955, 3708.765],
        'mean': 4657.49825,
        'last10': 3708.765,
        'final': 3539.0,
        'counts': (314, 0, 0, 320, 0, 860),
        'wins': [49, 68, 96, 101],
        'agent_losses': [0, 0, 0, 0],
        'earned': [14037.0, 18733.0, 30289.0, 31421.0],
        'tables': '054e8bb0db438b21',
    },
    ('exclusive', 'dynamic-tasks'): {
        'series': [3877.0325, 4342.7, 4228.0225, 4228.2275, 3935.1425, 5029.19, 4807.6725, 4007.0025, 4174.145, 4043.6725],
        'mean': 4267.28075,
        'last10': 4043.6725,
        'final': 3860.0,
        'counts': (331, 0, 0, 335, 0, 905),
        'wins': [86, 86, 81, 78],
        'agent_losses': [0, 0, 0, 0],
        'earned': [23462.0, 24099.0, 22484.0, 22138.0],
        'tables': '513cbb0e0df9a3e1',
    },
    ('exclusive', 'unreliable'): {
        'series': [3860.8075, 4836.0175, 3984.53, 3781.035, 4346.4025, 4230.4775, 4318.2375, 3781.785, 3836.3025, 4048.5975],
        'mean': 4102.41925,
        'last10': 4048.5975,
        'final': 4191.0,
        'counts': (445, 0, 0, 451, 0, 1141),
        'wins': [101, 122, 97, 109, 8, 8],
        'agent_losses': [0, 0, 0, 0, 0, 0],
        'earned': [23027.0, 25295.0, 20527.0, 23694.0, 1257.0, 1319.0],
        'tables': '5edd6d7f5ec82df9',
    },
    ('exclusive', 'traps'): {
        'series': [4393.47, 5104.285, 4488.15, 5072.72, 5506.545, 4916.2325, 4534.6475, 4402.4375, 5052.465, 5177.3675],
        'mean': 4864.832,
        'last10': 5177.3675,
        'final': 5600.0,
        'counts': (291, 0, 0, 295, 0, 785),
        'wins': [67, 96, 64, 64],
        'agent_losses': [0, 0, 0, 0],
        'earned': [21831.0, 28202.0, 19224.0, 18335.0],
        'tables': 'bcd90e816e007fb2',
    },
    ('auction', 'static'): {
        'series': [3969.2625, 4310.8425, 3847.4775, 3465.535, 3918.005, 3892.5975, 3670.05, 3520.9375, 3672.6125, 3841.7075],
        'mean': 3810.90275,
        'last10': 3841.7075,
        'final': 4178.0,
        'counts': (411, 0, 0, 414, 0, 1063),
        'wins': [98, 116, 95, 102],
        'agent_losses': [0, 0, 0, 0],
        'earned': [23870.0, 27351.0, 23245.0, 24527.0],
        'tables': '71935a097b2a3702',
    },
    ('auction', 'dynamic-agents'): {
        'series': [3969.2625, 4310.8425, 4004.035, 4105.145, 6164.585, 4909.935, 5219.15, 5859.87, 4183.8425, 3524.3675],
        'mean': 4625.1035,
        'last10': 3524.3675,
        'final': 3898.0,
        'counts': (323, 0, 0, 330, 0, 865),
        'wins': [48, 71, 98, 106],
        'agent_losses': [0, 0, 0, 0],
        'earned': [13573.0, 19446.0, 29755.0, 32203.0],
        'tables': '69f4413877190cb6',
    },
    ('auction', 'dynamic-tasks'): {
        'series': [3969.2625, 4310.8425, 4097.44, 4366.135, 3825.0925, 4654.0025, 4377.285, 4106.6475, 4303.065, 3846.71],
        'mean': 4185.64825,
        'last10': 3846.71,
        'final': 3674.0,
        'counts': (348, 0, 0, 351, 0, 925),
        'wins': [92, 89, 81, 86],
        'agent_losses': [0, 0, 0, 0],
        'earned': [24244.0, 23749.0, 21955.0, 23960.0],
        'tables': '5048e82893124b30',
    },
    ('auction', 'unreliable'): {
        'series': [3895.6625, 4579.39, 4508.35, 3954.8475, 4088.125, 4582.44, 4430.5325, 3886.5875, 3905.12, 3876.1925],
        'mean': 4170.72475,
        'last10': 3876.1925,
        'final': 3669.0,
        'counts': (444, 0, 0, 448, 0, 1135),
        'wins': [104, 124, 97, 106, 6, 7],
        'agent_losses': [0, 0, 0, 0, 0, 0],
        'earned': [23242.0, 26286.0, 20882.0, 22437.0, 930.0, 1161.0],
        'tables': 'bee261a26da0674d',
    },
    ('auction', 'traps'): {
        'series': [4276.1825, 5330.1525, 4162.1775, 3954.7775, 4975.625, 5223.51, 6070.905, 3869.915, 3719.4775, 5373.2125],
        'mean': 4695.5935,
        'last10': 5373.2125,
        'final': 6776.0,
        'counts': (321, 0, 0, 325, 0, 856),
        'wins': [93, 58, 76, 94],
        'agent_losses': [0, 0, 0, 0],
        'earned': [28134.0, 14937.0, 19812.0, 26281.0],
        'tables': '191335e040639503',
    },
    ('greedy', 'static'): {
        'series': [3012.6775, 3274.515, 3193.02, 3111.36, 3232.785, 3170.2125, 3261.9175, 3158.08, 3198.2925, 3163.6225],
        'mean': 3177.64825,
        'last10': 3163.6225,
        'final': 3176.0,
        'counts': (842, 0, 0, 845, 0, 1940),
        'wins': [152, 277, 210, 203],
        'agent_losses': [0, 0, 0, 0],
        'earned': [30252.0, 40226.0, 34573.0, 34088.0],
        'tables': '6af0086f527cd052',
    },
    ('greedy', 'dynamic-agents'): {
        'series': [3012.6775, 3274.515, 3412.625, 4245.11, 6083.28, 4753.82, 5140.54, 5888.1475, 4057.525, 3240.57],
        'mean': 4310.881,
        'last10': 3240.57,
        'final': 3140.0,
        'counts': (614, 0, 0, 621, 0, 1507),
        'wins': [69, 169, 186, 190],
        'agent_losses': [0, 0, 0, 0],
        'earned': [18397.0, 26920.0, 37437.0, 39193.0],
        'tables': '273f001f7daef9cc',
    },
    ('greedy', 'dynamic-tasks'): {
        'series': [3012.6775, 3274.515, 3210.3875, 3257.485, 3224.245, 3157.8075, 3289.66, 3163.245, 3241.875, 3208.66],
        'mean': 3204.05575,
        'last10': 3208.66,
        'final': 3460.0,
        'counts': (812, 0, 0, 816, 0, 1895),
        'wins': [183, 221, 221, 187],
        'agent_losses': [0, 0, 0, 0],
        'earned': [32236.0, 35760.0, 35238.0, 32990.0],
        'tables': '65baddce340e200c',
    },
    ('greedy', 'unreliable'): {
        'series': [3214.53, 3886.2475, 3461.985, 3333.48, 3284.7475, 3560.625, 3424.5575, 3592.9525, 3762.0175, 3813.12],
        'mean': 3533.42625,
        'last10': 3813.12,
        'final': 3634.0,
        'counts': (818, 0, 0, 824, 0, 1902),
        'wins': [154, 254, 199, 195, 7, 9],
        'agent_losses': [0, 0, 0, 0, 0, 0],
        'earned': [29655.0, 35866.0, 30785.0, 30466.0, 899.0, 1296.0],
        'tables': '8a4dd8d9230544a8',
    },
    ('greedy', 'traps'): {
        'series': [3144.7975, 3555.21, 3799.5175, 3416.0925, 4444.2475, 4880.12, 3455.49, 3897.365, 3355.4875, 3266.555],
        'mean': 3721.48825,
        'last10': 3266.555,
        'final': 3223.0,
        'counts': (649, 0, 0, 653, 0, 1591),
        'wins': [135, 209, 159, 146],
        'agent_losses': [0, 0, 0, 0],
        'earned': [31484.0, 32851.0, 30839.0, 26383.0],
        'tables': '755151a5c1aef5d8',
    },
    ('random', 'static'): {
        'series': [4266.6275, 5380.5125, 5855.055, 5395.8075, 5934.605, 6126.135, 6166.025, 6218.0275, 6423.2025, 6790.725],
        'mean': 5855.67225,
        'last10': 6790.725,
        'final': 6506.0,
        'counts': (299, 49, 0, 352, 0, 832),
        'wins': [80, 79, 74, 66],
        'agent_losses': [8, 13, 15, 13],
        'earned': [23287.0, 22208.0, 21293.0, 21746.0],
        'tables': '4a9dcaf50980cfa7',
    },
    ('random', 'dynamic-agents'): {
        'series': [4266.6275, 5380.5125, 5963.9875, 6624.6975, 8875.8075, 9567.185, 8112.375, 8275.62, 7002.3125, 5969.0675],
        'mean': 7003.81925,
        'last10': 5969.0675,
        'final': 5486.0,
        'counts': (248, 27, 0, 282, 0, 692),
        'wins': [43, 52, 74, 79],
        'agent_losses': [3, 5, 13, 6],
        'earned': [12244.0, 17514.0, 27745.0, 29809.0],
        'tables': '3ca101db5e6e9bdc',
    },
    ('random', 'dynamic-tasks'): {
        'series': [4266.6275, 5380.5125, 5598.75, 6009.845, 6742.0675, 6023.64, 5584.0325, 5707.51, 5960.63, 5928.31],
        'mean': 5720.1925,
        'last10': 5928.31,
        'final': 7248.0,
        'counts': (304, 44, 0, 352, 0, 836),
        'wins': [83, 85, 71, 65],
        'agent_losses': [4, 9, 14, 17],
        'earned': [25772.0, 25376.0, 17990.0, 18825.0],
        'tables': '4e91a45dd6753c4a',
    },
    ('random', 'unreliable'): {
        'series': [4308.325, 5549.64, 6132.02, 5736.3075, 5829.475, 6253.3175, 6010.6025, 5729.2725, 5577.0825, 5249.6125],
        'mean': 5637.5655,
        'last10': 5249.6125,
        'final': 5497.0,
        'counts': (305, 85, 0, 396, 0, 857),
        'wins': [72, 81, 72, 76, 3, 1],
        'agent_losses': [16, 15, 11, 15, 12, 16],
        'earned': [19080.0, 23982.0, 22383.0, 22156.0, 640.0, 145.0],
        'tables': 'fc327720c409cafe',
    },
    ('random', 'traps'): {
        'series': [4357.35, 7467.0125, 9839.95, 6803.7375, 6395.57, 5918.685, 6143.5425, 6800.4, 6272.525, 6649.005],
        'mean': 6664.77775,
        'last10': 6649.005,
        'final': 6709.0,
        'counts': (260, 49, 0, 313, 0, 727),
        'wins': [60, 68, 73, 59],
        'agent_losses': [12, 16, 9, 12],
        'earned': [20119.0, 24337.0, 22654.0, 17754.0],
        'tables': '417a377bdc46d3e0',
    },
    ('complex-abandon', 'static'): {
        'series': [4798.9825, 6666.43, 6598.435, 6684.2025, 5394.5575, 3749.885, 4056.7025, 4277.1425, 4281.585, 4134.655],
        'mean': 5064.25775,
        'last10': 4134.655,
        'final': 4611.0,
        'counts': (285, 208, 37, 534, 0, 4000),
        'wins': [70, 77, 68, 70],
        'agent_losses': [52, 51, 53, 52],
        'earned': [27730.0, 25891.0, 24644.0, 24727.0],
        'tables': '6cd2dc125cd107de',
    },
    ('complex-abandon', 'dynamic-agents'): {
        'series': [4798.9825, 6666.43, 6709.61, 7417.0075, 8186.2775, 6481.4875, 6590.4125, 6377.7925, 4838.61, 3774.2175],
        'mean': 6184.08275,
        'last10': 3774.2175,
        'final': 3345.0,
        'counts': (217, 148, 18, 390, 0, 4000),
        'wins': [28, 48, 67, 74],
        'agent_losses': [32, 29, 44, 43],
        'earned': [11240.0, 20543.0, 31983.0, 34335.0],
        'tables': '50fb19aa18bb787a',
    },
    ('complex-abandon', 'dynamic-tasks'): {
        'series': [4798.9825, 6666.43, 6229.3225, 5152.3075, 5740.195, 5202.165, 5769.16, 5310.325, 4398.965, 4332.3],
        'mean': 5360.01525,
        'last10': 4332.3,
        'final': 4034.0,
        'counts': (239, 189, 24, 456, 0, 4000),
        'wins': [46, 76, 55, 62],
        'agent_losses': [49, 36, 52, 52],
        'earned': [19755.0, 32651.0, 22058.0, 24935.0],
        'tables': 'a78dc8be8950b798',
    },
    ('complex-abandon', 'unreliable'): {
        'series': [4718.0375, 6653.225, 6210.215, 6505.72, 4853.5675, 3616.0275, 3980.1975, 4413.1525, 4068.8475, 4493.025],
        'mean': 4951.2015,
        'last10': 4493.025,
        'final': 4536.0,
        'counts': (287, 255, 37, 585, 0, 4000),
        'wins': [66, 70, 69, 78, 3, 1],
        'agent_losses': [53, 60, 55, 39, 25, 23],
        'earned': [24919.0, 24869.0, 23758.0, 28182.0, 446.0, 158.0],
        'tables': '0208fb1e2c7f0e9e',
    },
    ('complex-abandon', 'traps'): {
        'series': [4772.83, 6785.15, 6610.185, 6570.05, 4834.7075, 4057.3725, 3821.2475, 3884.1275, 4288.8625, 4583.4575],
        'mean': 5020.799,
        'last10': 4583.4575,
        'final': 4884.0,
        'counts': (285, 206, 35, 530, 0, 4000),
        'wins': [61, 86, 60, 78],
        'agent_losses': [57, 43, 55, 51],
        'earned': [22796.0, 30159.0, 21466.0, 28171.0],
        'tables': '65189924abaa2ca2',
    },
    ('evolved', 'static'): {
        'series': [3961.05, 5922.15, 5672.145, 3872.285, 3916.3525, 3582.425, 3729.505, 3704.455, 3658.23, 3478.7],
        'mean': 4149.72975,
        'last10': 3478.7,
        'final': 3904.0,
        'counts': (461, 144, 0, 609, 0, 1228),
        'wins': [100, 141, 105, 115],
        'agent_losses': [43, 33, 34, 34],
        'earned': [25136.0, 30107.0, 25045.0, 27225.0],
        'tables': 'cf6063e629227db6',
    },
    ('evolved', 'dynamic-agents'): {
        'series': [3961.05, 5922.15, 5868.42, 5382.195, 5742.1675, 5964.0175, 5278.22, 6220.6725, 4487.79, 3504.0275],
        'mean': 5233.071,
        'last10': 3504.0275,
        'final': 3530.0,
        'counts': (315, 82, 0, 404, 0, 870),
        'wins': [41, 75, 94, 105],
        'agent_losses': [12, 16, 28, 26],
        'earned': [13589.0, 21823.0, 28651.0, 32787.0],
        'tables': '17bee05b8c35a8d0',
    },
    ('evolved', 'dynamic-tasks'): {
        'series': [3961.05, 5922.15, 5469.6825, 4342.6575, 3872.65, 3533.9875, 3703.305, 3670.6725, 3511.3175, 3384.1225],
        'mean': 4137.1595,
        'last10': 3384.1225,
        'final': 3150.0,
        'counts': (460, 129, 0, 593, 0, 1199),
        'wins': [116, 110, 115, 119],
        'agent_losses': [28, 39, 29, 33],
        'earned': [28799.0, 23998.0, 28036.0, 26545.0],
        'tables': '343f2d639247a8cf',
    },
    ('evolved', 'unreliable'): {
        'series': [3953.0575, 5856.1825, 5363.6125, 4395.2975, 3369.9775, 3759.28, 3449.8275, 3707.51, 3591.22, 3484.8325],
        'mean': 4093.07975,
        'last10': 3484.8325,
        'final': 3856.0,
        'counts': (480, 200, 0, 686, 0, 1281),
        'wins': [101, 149, 106, 122, 1, 1],
        'agent_losses': [30, 35, 38, 36, 30, 31],
        'earned': [26701.0, 30183.0, 23790.0, 27159.0, 246.0, 164.0],
        'tables': '8b6a752a1ea104ad',
    },
    ('evolved', 'traps'): {
        'series': [3992.68, 5839.9775, 5945.9075, 4545.1725, 3828.03, 3667.76, 3860.695, 3879.885, 3669.0275, 4502.0575],
        'mean': 4373.11925,
        'last10': 4502.0575,
        'final': 3549.0,
        'counts': (397, 142, 0, 542, 0, 1089),
        'wins': [100, 82, 105, 110],
        'agent_losses': [32, 50, 32, 28],
        'earned': [27840.0, 22129.0, 26582.0, 26489.0],
        'tables': '89a8b30605f5325d',
    },
}


@pytest.mark.parametrize("method,experiment", sorted(EXPECTED))
def test_results_are_exactly_those_of_the_release(method, experiment):
    cfg = short_experiment(experiment)
    got = figures(simulate(cfg, method_for(method), SEED, experiment))
    assert got == EXPECTED[(method, experiment)]


def test_the_short_schedules_change_something():
    # the compressed schedules do act inside the horizon: presence and homes change
    agents = short_experiment("dynamic-agents")
    assert agents.present_at(1200) == (False, True, True, True)
    assert agents.present_at(1600) == (False, False, True, True)
    tasks = short_experiment("dynamic-tasks")
    assert tasks.homes_at(999) == RING and tasks.homes_at(1000) == RING[1:] + RING[:1]
