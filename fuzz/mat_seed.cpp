// Writes the MATLAB file fuzz_mat starts from (fuzz/run.sh): t (1x20), pose (20x3) and a struct
// lab with a field height (20x1), in the version asked for (5 or 73).
// Usage: mat_seed OUT.mat [5|73]
#include <matio.h>

#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: mat_seed OUT.mat [5|73]\n");
    return 2;
  }
  const bool v73 = argc > 2 && std::string(argv[2]) == "73";
  constexpr std::size_t n = 20;
  std::vector<double> t(n), pose(3 * n), height(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = 0.05 * static_cast<double>(i);
    for (std::size_t c = 0; c < 3; ++c) pose[i + c * n] = 0.1 * static_cast<double>(c + i);
    height[i] = 1.0 + 0.01 * static_cast<double>(i);
  }
  mat_t* mat = Mat_CreateVer(argv[1], nullptr, v73 ? MAT_FT_MAT73 : MAT_FT_MAT5);
  if (!mat) return 1;
  std::size_t row[2] = {1, n}, matrix[2] = {n, 3}, column[2] = {n, 1}, one[2] = {1, 1};
  const char* fields[2] = {"height", nullptr};
  matvar_t* lab = Mat_VarCreateStruct2("lab", 2, one, fields);
  Mat_VarSetStructFieldByName(lab, "height", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, column, height.data(), 0));
  int bad = 0;
  for (matvar_t* v : {Mat_VarCreate("t", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, row, t.data(), 0),
                      Mat_VarCreate("pose", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, matrix, pose.data(), 0), lab}) {
    bad |= Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  }
  Mat_Close(mat);
  return bad ? 1 : 0;
}
