#include "core/meanfield/cvode_integrator.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cstdlib>
#include <cstring>

namespace gran {
namespace {

// RAII deleters: each SUNDIALS handle is freed by its own call.
struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct SolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct MemDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};

std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'd by CVODE
  std::string out = name ? name : "?";
  std::free(name);
  return out;
}

}  // namespace

// Declared in reverse order of destruction: cvode memory goes first, the
// context last.
struct CvodeIntegrator::Handles {
  std::unique_ptr<_SUNContext, ContextDeleter> ctx;
  std::unique_ptr<_generic_N_Vector, VectorDeleter> y;
  std::unique_ptr<_generic_N_Vector, VectorDeleter> atol;
  std::unique_ptr<_generic_N_Vector, VectorDeleter> constraints;
  std::unique_ptr<_generic_N_Vector, VectorDeleter> dky;  // dense-output scratch
  std::unique_ptr<_generic_SUNMatrix, MatrixDeleter> A;
  std::unique_ptr<_generic_SUNLinearSolver, SolverDeleter> LS;
  std::unique_ptr<void, MemDeleter> mem;
};

struct CvodeCallbacks {
  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    try {
      return self->f_(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot)) ? 0 : 1;
    } catch (...) {
      self->pending_ = std::current_exception();
      return -1;
    }
  }
  static int jac(realtype t, N_Vector y, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector,
                 N_Vector) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    try {
      // SUNDenseMatrix data are contiguous and column-major, leading dimension M.
      return self->jac_(t, N_VGetArrayPointer(y), SUNDenseMatrix_Data(J)) ? 0 : 1;
    } catch (...) {
      self->pending_ = std::current_exception();
      return -1;
    }
  }
  static int root(realtype t, N_Vector y, realtype* g, void* data) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    try {
      self->g_(t, N_VGetArrayPointer(y), g);
      return 0;
    } catch (...) {
      self->pending_ = std::current_exception();
      return -1;
    }
  }
  static void error(int, const char* module, const char* function, char* msg, void* data) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    self->last_message_ = std::string(module ? module : "") + "::" + (function ? function : "") +
                          ": " + (msg ? msg : "");
  }
};

void CvodeIntegrator::check(int flag, const char* call) const {
  if (flag >= 0) return;
  std::string what = std::string("CVODE ") + call + " failed with " + flag_name(flag) + " (" +
                     std::to_string(flag) + ")";
  if (!last_message_.empty()) what += ": " + last_message_;
  throw CvodeError(what, flag);
}

CvodeIntegrator::CvodeIntegrator(int dimension, RhsFn f, JacFn jac, const Options& options,
                                 double t0, const double* y0)
    : n_(dimension), f_(std::move(f)), jac_(std::move(jac)), h_(std::make_unique<Handles>()) {
  if (n_ <= 0) throw std::invalid_argument("CvodeIntegrator: dimension must be > 0");
  if (!f_) throw std::invalid_argument("CvodeIntegrator: no right-hand side");
  if (!options.atol.empty() && static_cast<int>(options.atol.size()) != n_)
    throw std::invalid_argument("CvodeIntegrator: atol has " + std::to_string(options.atol.size()) +
                                " entries, the system " + std::to_string(n_));
  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0 || !ctx)
    throw CvodeError("SUNContext_Create failed", -1);
  h_->ctx.reset(ctx);
  h_->y.reset(N_VNew_Serial(n_, ctx));
  if (!h_->y) throw CvodeError("N_VNew_Serial failed", -1);
  std::memcpy(N_VGetArrayPointer(h_->y.get()), y0, sizeof(double) * n_);
  h_->mem.reset(CVodeCreate(CV_BDF, ctx));
  if (!h_->mem) throw CvodeError("CVodeCreate failed", -1);
  void* mem = h_->mem.get();
  check(CVodeSetErrHandlerFn(mem, &CvodeCallbacks::error, this), "CVodeSetErrHandlerFn");
  check(CVodeInit(mem, &CvodeCallbacks::rhs, t0, h_->y.get()), "CVodeInit");
  check(CVodeSetUserData(mem, this), "CVodeSetUserData");
  if (!options.atol.empty()) {
    h_->atol.reset(N_VNew_Serial(n_, ctx));
    if (!h_->atol) throw CvodeError("N_VNew_Serial failed", -1);
    std::memcpy(N_VGetArrayPointer(h_->atol.get()), options.atol.data(), sizeof(double) * n_);
    check(CVodeSVtolerances(mem, options.rtol, h_->atol.get()), "CVodeSVtolerances");
  } else {
    check(CVodeSStolerances(mem, options.rtol, options.atol_all), "CVodeSStolerances");
  }
  h_->A.reset(SUNDenseMatrix(n_, n_, ctx));
  if (!h_->A) throw CvodeError("SUNDenseMatrix failed", -1);
  h_->LS.reset(SUNLinSol_Dense(h_->y.get(), h_->A.get(), ctx));
  if (!h_->LS) throw CvodeError("SUNLinSol_Dense failed", -1);
  check(CVodeSetLinearSolver(mem, h_->LS.get(), h_->A.get()), "CVodeSetLinearSolver");
  if (jac_) check(CVodeSetJacFn(mem, &CvodeCallbacks::jac), "CVodeSetJacFn");
  check(CVodeSetMaxNumSteps(mem, options.max_steps), "CVodeSetMaxNumSteps");
  if (options.max_step > 0.0) check(CVodeSetMaxStep(mem, options.max_step), "CVodeSetMaxStep");
  if (options.positive) {
    // 2.0 means "> 0": CVODE rejects and shrinks a step that would leave it.
    h_->constraints.reset(N_VNew_Serial(n_, ctx));
    if (!h_->constraints) throw CvodeError("N_VNew_Serial failed", -1);
    N_VConst(2.0, h_->constraints.get());
    check(CVodeSetConstraints(mem, h_->constraints.get()), "CVodeSetConstraints");
  }
}

CvodeIntegrator::~CvodeIntegrator() = default;

void CvodeIntegrator::reset(double t0, const double* y0) {
  std::memcpy(N_VGetArrayPointer(h_->y.get()), y0, sizeof(double) * n_);
  check(CVodeReInit(h_->mem.get(), t0, h_->y.get()), "CVodeReInit");
}

void CvodeIntegrator::set_roots(int count, RootFn g, const std::vector<int>& directions) {
  if (count <= 0 || !g) throw std::invalid_argument("CvodeIntegrator::set_roots: no roots");
  g_ = std::move(g);
  nroots_ = count;
  check(CVodeRootInit(h_->mem.get(), count, &CvodeCallbacks::root), "CVodeRootInit");
  if (!directions.empty()) {
    if (static_cast<int>(directions.size()) != count)
      throw std::invalid_argument("CvodeIntegrator::set_roots: one direction per root");
    std::vector<int> dirs(directions);
    check(CVodeSetRootDirection(h_->mem.get(), dirs.data()), "CVodeSetRootDirection");
  }
  check(CVodeSetNoInactiveRootWarn(h_->mem.get()), "CVodeSetNoInactiveRootWarn");
}

CvodeIntegrator::Stop CvodeIntegrator::advance(double t_out, double* y, double* t) {
  realtype tret = 0.0;
  last_message_.clear();
  const int flag = CVode(h_->mem.get(), t_out, h_->y.get(), &tret, CV_NORMAL);
  if (pending_) {
    auto e = pending_;
    pending_ = nullptr;
    std::rethrow_exception(e);
  }
  check(flag, "CVode");
  std::memcpy(y, N_VGetArrayPointer(h_->y.get()), sizeof(double) * n_);
  *t = tret;
  return flag == CV_ROOT_RETURN ? Stop::kRoot : Stop::kReachedTime;
}

void CvodeIntegrator::step(double t_stop, double* y, double* t) {
  void* mem = h_->mem.get();
  last_message_.clear();
  check(CVodeSetStopTime(mem, t_stop), "CVodeSetStopTime");
  realtype tret = 0.0;
  const int flag = CVode(mem, t_stop, h_->y.get(), &tret, CV_ONE_STEP);
  if (pending_) {
    auto e = pending_;
    pending_ = nullptr;
    std::rethrow_exception(e);
  }
  check(flag, "CVode(CV_ONE_STEP)");
  std::memcpy(y, N_VGetArrayPointer(h_->y.get()), sizeof(double) * n_);
  *t = tret;
}

void CvodeIntegrator::dense_output(double t, int k, double* out) const {
  if (!h_->dky) {
    h_->dky.reset(N_VNew_Serial(n_, h_->ctx.get()));
    if (!h_->dky) throw CvodeError("N_VNew_Serial failed", -1);
  }
  check(CVodeGetDky(h_->mem.get(), t, k, h_->dky.get()), "CVodeGetDky");
  std::memcpy(out, N_VGetArrayPointer(h_->dky.get()), sizeof(double) * n_);
}

std::vector<int> CvodeIntegrator::root_info() const {
  std::vector<int> info(nroots_);
  if (nroots_ > 0) check(CVodeGetRootInfo(h_->mem.get(), info.data()), "CVodeGetRootInfo");
  return info;
}

CvodeIntegrator::Stats CvodeIntegrator::stats() const {
  Stats s;
  void* mem = h_->mem.get();
  check(CVodeGetNumSteps(mem, &s.steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(mem, &s.rhs_evals), "CVodeGetNumRhsEvals");
  check(CVodeGetNumJacEvals(mem, &s.jac_evals), "CVodeGetNumJacEvals");
  check(CVodeGetNumLinSolvSetups(mem, &s.lin_setups), "CVodeGetNumLinSolvSetups");
  check(CVodeGetNumErrTestFails(mem, &s.error_test_fails), "CVodeGetNumErrTestFails");
  check(CVodeGetNumNonlinSolvConvFails(mem, &s.nonlin_conv_fails),
        "CVodeGetNumNonlinSolvConvFails");
  return s;
}

}  // namespace gran
