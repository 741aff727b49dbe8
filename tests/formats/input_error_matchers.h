#pragma once
// Checks shared by the format reader tests: a parse must throw InputError naming the file and the 1-based line.
#include <gtest/gtest.h>

#include <string>

#include "imualign/core/error.h"

/// Runs `expr`, expects InputError with file() == file, line() == line and `fragment` in the message.
#define EXPECT_INPUT_ERROR(expr, file_name, line_no, fragment)                                              \
  do {                                                                                                      \
    try {                                                                                                   \
      (void)(expr);                                                                                         \
      ADD_FAILURE() << "expected InputError from " #expr;                                                   \
    } catch (const ::imualign::InputError& e) {                                                             \
      EXPECT_EQ(e.file(), std::string(file_name)) << e.what();                                              \
      EXPECT_EQ(e.line(), static_cast<long>(line_no)) << e.what();                                          \
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)                                    \
          << "message '" << e.what() << "' lacks '" << (fragment) << "'";                                   \
      EXPECT_EQ(std::string(e.what()).rfind(std::string(file_name) + ":" + std::to_string(line_no), 0), 0u) \
          << e.what();                                                                                      \
    }                                                                                                       \
  } while (false)
