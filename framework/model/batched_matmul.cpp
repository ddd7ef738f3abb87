#include "framework/model/batched_matmul.h"

#include <ATen/Parallel.h>

#include <atomic>
#include <climits>
#include <vector>

extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);

namespace effort {
namespace {

/// How BLAS (column-major) reads one row-major matrix operand of `rows` x `cols`: its transpose
/// is column-major with leading dimension = the row stride when the columns are contiguous;
/// otherwise (rows contiguous) the matrix itself is, and BLAS is told to transpose it.
struct Operand {
  char op = 'N';
  int ld = 1;
};
bool operand_of(const torch::Tensor& x, Operand* o) {
  const int64_t rows = x.size(-2), cols = x.size(-1), sr = x.stride(-2), sc = x.stride(-1);
  if (sr >= INT_MAX || sc >= INT_MAX) return false;
  if ((sc == 1 || cols == 1) && sr >= std::max<int64_t>(1, cols)) {
    o->op = 'N', o->ld = static_cast<int>(sr);
    return true;
  }
  if ((sr == 1 || rows == 1) && sc >= std::max<int64_t>(1, rows)) {
    o->op = 'T', o->ld = static_cast<int>(sc);
    return true;
  }
  return false;
}

/// Offsets (in elements) of each matrix of x over its leading dimensions, in row-major order.
std::vector<int64_t> matrix_offsets(const torch::Tensor& x) {
  const int64_t lead = x.dim() - 2;
  int64_t count = 1;
  for (int64_t d = 0; d < lead; ++d) count *= x.size(d);
  std::vector<int64_t> out(static_cast<size_t>(count));
  for (int64_t i = 0; i < count; ++i) {
    int64_t rest = i, offset = 0;
    for (int64_t d = lead - 1; d >= 0; --d) {
      offset += (rest % x.size(d)) * x.stride(d);
      rest /= x.size(d);
    }
    out[static_cast<size_t>(i)] = offset;
  }
  return out;
}

bool runs_here(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.dim() < 3 || a.dim() != b.dim() || a.scalar_type() != torch::kFloat32 || b.scalar_type() != torch::kFloat32 ||
      !a.device().is_cpu() || !b.device().is_cpu() || a.size(-1) != b.size(-2))
    return false;
  for (int64_t d = 0; d + 2 < a.dim(); ++d)
    if (a.size(d) != b.size(d)) return false;
  // A contiguous copy's leading dimension must fit BLAS's int too.
  const int64_t limit = INT_MAX;
  return a.size(-2) * a.size(-1) < limit && b.size(-2) * b.size(-1) < limit && a.size(-2) * b.size(-1) < limit;
}

torch::Tensor product(torch::Tensor a, torch::Tensor b) {
  Operand oa, ob;
  if (!operand_of(a, &oa)) a = a.contiguous(), operand_of(a, &oa);
  if (!operand_of(b, &ob)) b = b.contiguous(), operand_of(b, &ob);
  const int m = static_cast<int>(a.size(-2)), k = static_cast<int>(a.size(-1)), n = static_cast<int>(b.size(-1));
  std::vector<int64_t> shape(a.sizes().begin(), a.sizes().end() - 2);
  shape.push_back(m), shape.push_back(n);
  auto c = torch::empty(shape, a.options());
  if (c.numel() == 0) return c;
  if (k == 0) return c.zero_();
  const auto off_a = matrix_offsets(a), off_b = matrix_offsets(b);
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* pc = c.data_ptr<float>();
  const int64_t count = static_cast<int64_t>(off_a.size()), size_c = static_cast<int64_t>(m) * n;
  // Row-major C = A B is column-major C^T = B^T A^T: B's operand first.
  const float one = 1, zero = 0;
  // About 32k multiply-adds per task, so that small matrices are not one task each.
  const double work = static_cast<double>(size_c) * k;
  const int64_t grain = work >= 32768 ? 1 : static_cast<int64_t>(32768 / std::max(1.0, work));
  at::parallel_for(0, count, grain, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i)
      sgemm_(&ob.op, &oa.op, &n, &m, &k, &one, pb + off_b[static_cast<size_t>(i)], &ob.ld,
             pa + off_a[static_cast<size_t>(i)], &oa.ld, &zero, pc + i * size_c, &n);
  });
  return c;
}

class BatchedMatmul : public torch::autograd::Function<BatchedMatmul> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& a, const torch::Tensor& b) {
    ctx->save_for_backward({a, b});
    return product(a, b);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &a = saved[0], &b = saved[1], &g = grad[0];
    torch::Tensor ga, gb;
    // Under create_graph the gradients must carry a graph of their own: this function again.
    auto times = [](const torch::Tensor& x, const torch::Tensor& y) {
      return torch::GradMode::is_enabled() ? BatchedMatmul::apply(x, y) : product(x, y);
    };
    if (ctx->needs_input_grad(0)) ga = times(g, b.transpose(-2, -1));
    if (ctx->needs_input_grad(1)) gb = times(a.transpose(-2, -1), g);
    return {ga, gb};
  }
};

std::atomic<bool> g_enabled{true};

}  // namespace

void set_batched_matmul_enabled(bool on) { g_enabled = on; }

torch::Tensor batched_matmul(const torch::Tensor& a, const torch::Tensor& b) {
  if (!g_enabled || !runs_here(a, b)) return torch::matmul(a, b);
  return BatchedMatmul::apply(a, b);
}

}  // namespace effort
