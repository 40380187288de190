// Test data: the G9 thruster layout of ground_sim/src/ground_sim/vehicles/heracles_lae.yaml
// (positions [m] and unit force directions in chaser body axes, 10 N each), and the body
// wrench it produces. Shared by test_alloc.c and test_attitude.c.
#ifndef TEST_G9_LAYOUT_H
#define TEST_G9_LAYOUT_H

#include "gnc/alloc.h"
#include "gnc/vec3.h"

static const double G9_FORCE_N = 10.0;
static const double G9_POS[GNC_ALLOC_THRUSTERS][3] = {
    {0.4, 1.5, 0.0},  {0.4, 0.0, 1.5},  {0.4, -1.5, 0.0},  {0.4, 0.0, -1.5},
    {-0.4, 1.5, 0.0}, {-0.4, 0.0, 1.5}, {-0.4, -1.5, 0.0}, {-0.4, 0.0, -1.5},
    {0.0, 1.5, 0.0},  {0.0, 0.0, 1.5},  {0.0, -1.5, 0.0},  {0.0, 0.0, -1.5},
    {0.0, 1.5, 0.0},  {0.0, 0.0, 1.5},  {0.0, -1.5, 0.0},  {0.0, 0.0, -1.5},
};
static const double G9_DIR[GNC_ALLOC_THRUSTERS][3] = {
    {-1, 0, 0}, {-1, 0, 0}, {-1, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0},
    {0, 0, 1},  {0, -1, 0}, {0, 0, -1}, {0, 1, 0},  {0, 0, -1}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0},
};

// wrench = sum_j w_j F [d_j; p_j x d_j] for per-thruster weights w (duty or on/off).
static void g9_wrench(const double w[GNC_ALLOC_THRUSTERS], double wrench[GNC_ALLOC_DOF])
{
    for (unsigned i = 0U; i < GNC_ALLOC_DOF; i++) {
        wrench[i] = 0.0;
    }
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        double n[3];
        gnc_v3_cross(G9_POS[j], G9_DIR[j], n);
        for (unsigned k = 0U; k < 3U; k++) {
            wrench[k] += w[j] * G9_FORCE_N * G9_DIR[j][k];
            wrench[3U + k] += w[j] * G9_FORCE_N * n[k];
        }
    }
}

// Hand-derived duty table for this layout.
// Each unit demand uses the cheapest pair (or quad) of thrusters whose other force and torque
// components cancel exactly, so every entry is a pure force or a pure couple:
//   +-Fx: the four axial thrusters firing that way, 1/40 each (4 x 10 N).
//   +-Fy, +-Fz: two tangential thrusters with opposite Nx, 1/20 each.
//   +-Nx: the four tangential thrusters with that Nx (1.5 m lever), 1/60 each (4 x 15 N.m).
//   +-Ny, +-Nz: a front and a back axial thruster (forces cancel, 1.5 m lever), 1/30 each.
// The ground LP (seed notes G10, eq. 33) finds solutions of the same cost (test_alloc.c checks).

#define A40 (1.0 / 40.0)
#define A20 (1.0 / 20.0)
#define A60 (1.0 / 60.0)
#define A30 (1.0 / 30.0)

static const double g9_pos[GNC_ALLOC_DOF][GNC_ALLOC_THRUSTERS] = {
    // 0    1    2    3    4    5    6    7    8    9    10   11   12   13   14   15
    {0, 0, 0, 0, A40, A40, A40, A40, 0, 0, 0, 0, 0, 0, 0, 0},    // +Fx
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, A20, 0, A20, 0, 0},        // +Fy
    {0, 0, 0, 0, 0, 0, 0, 0, A20, 0, 0, 0, 0, 0, A20, 0},        // +Fz
    {0, 0, 0, 0, 0, 0, 0, 0, A60, A60, A60, A60, 0, 0, 0, 0},    // +Nx
    {0, 0, 0, A30, 0, A30, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},        // +Ny
    {A30, 0, 0, 0, 0, 0, A30, 0, 0, 0, 0, 0, 0, 0, 0, 0},        // +Nz
};

static const double g9_neg[GNC_ALLOC_DOF][GNC_ALLOC_THRUSTERS] = {
    {A40, A40, A40, A40, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},    // -Fx
    {0, 0, 0, 0, 0, 0, 0, 0, 0, A20, 0, 0, 0, 0, 0, A20},        // -Fy
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, A20, 0, A20, 0, 0, 0},        // -Fz
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, A60, A60, A60, A60},    // -Nx
    {0, A30, 0, 0, 0, 0, 0, A30, 0, 0, 0, 0, 0, 0, 0, 0},        // -Ny
    {0, 0, A30, 0, A30, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},        // -Nz
};

static const gnc_alloc_table_t G9_TABLE = {g9_pos, g9_neg};


#endif
